//! The node's six parameter services (`~/list_parameters`, `~/describe_parameters`,
//! `~/get_parameters`, `~/get_parameter_types`, `~/set_parameters`,
//! `~/set_parameters_atomically`, rcl_interfaces), served by [`super::service::serve`] so that
//! each request is answered in its client's mapping (ros2-client's own parameter services know
//! only the sample-identity one, so the node starts without them).
//!
//! The parameters themselves stay ros2-client's: every answer is computed on the node loop
//! from the node's parameter store (values, `set_parameter` with the node's validator and set
//! action, `/parameter_events`), with the answers ros2-client's services gave: unknown names
//! get `NOT_SET` values and types and an "unknown parameter" descriptor; listing follows
//! rclcpp's prefix and depth rules. `set_parameters_atomically` checks every value first and
//! sets none if one is refused; the changes are then published one `ParameterEvent` each.

use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Node, Parameter, ParameterDescriptor, ParameterValue};
use std::collections::BTreeMap;
use std::sync::Arc;
use tokio::sync::{mpsc, oneshot};

/// Work for the node loop: a closure run with the node.
pub type NodeCall = Box<dyn FnOnce(&Node) + Send>;

/// Checks a value as the node's validator does (before any value of an atomic set is applied).
pub type Check = Arc<dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync>;

/// Ask the node loop for `f(node)`.
async fn on_node<T: Send + 'static>(
    calls: &mpsc::UnboundedSender<NodeCall>,
    f: impl FnOnce(&Node) -> T + Send + 'static,
) -> Option<T> {
    let (tx, rx) = oneshot::channel();
    calls
        .send(Box::new(move |node: &Node| {
            let _ = tx.send(f(node));
        }))
        .ok()?;
    rx.await.ok()
}

/// The descriptor `describe_parameters` gives `name` with value `value`.
fn describe(
    descriptors: &BTreeMap<String, ParameterDescriptor>,
    name: &str,
    value: Option<ParameterValue>,
) -> ParameterDescriptor {
    match (value, descriptors.get(name)) {
        (Some(v), Some(d)) => ParameterDescriptor {
            param_type: v.to_parameter_type(),
            ..d.clone()
        },
        (Some(v), None) => ParameterDescriptor::from_value(name, &v),
        (None, _) => ParameterDescriptor::unknown(name),
    }
}

/// `list_parameters` over `names`, with rclcpp's rules: without prefixes, the names with fewer
/// than `depth` `.` separators (0: any); with prefixes, the names equal to one or under
/// `prefix.` within `depth` more levels; `prefixes` are the namespaces of the names listed.
pub fn list(names: &[String], prefixes: &[String], depth: u64) -> ListParametersResult {
    let within = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
    let mut out = ListParametersResult {
        names: vec![],
        prefixes: vec![],
    };
    for name in names {
        let all = prefixes.is_empty() && within(name);
        let under = prefixes.iter().any(|p| {
            name == p
                || name
                    .strip_prefix(p.as_str())
                    .and_then(|rest| rest.strip_prefix('.'))
                    .is_some_and(|rest| within(&format!(".{rest}")))
        });
        if all || under {
            out.names.push(name.clone());
            if let Some((ns, _)) = name.rsplit_once('.') {
                if !out.prefixes.iter().any(|p| p == ns) {
                    out.prefixes.push(ns.to_string());
                }
            }
        }
    }
    out
}

/// Why `value` cannot be set on `node` (ros2-client's rules: declared, same type, the check).
fn refusal(node: &Node, check: &Check, name: &str, value: &ParameterValue) -> Option<String> {
    let Some(existing) = node.get_parameter(name) else {
        return Some(format!(
            "Setting undeclared parameter '{name}' is not allowed."
        ));
    };
    if !matches!(value, ParameterValue::NotSet)
        && !matches!(existing, ParameterValue::NotSet)
        && std::mem::discriminant(&existing) != std::mem::discriminant(value)
    {
        return Some(format!(
            "Cannot change type of parameter '{name}' from {:?} to {:?}.",
            existing.to_parameter_type(),
            value.to_parameter_type()
        ));
    }
    if name == "use_sim_time" {
        return (!matches!(value, ParameterValue::Boolean(_)))
            .then(|| format!("Parameter '{name}' must be Boolean."));
    }
    check(name, value).err()
}

fn result(r: Result<(), String>) -> raw::SetParametersResult {
    r.into()
}

/// Serve the six parameter services on `node`; their answers are computed by the closures
/// sent on `calls` (the node loop runs them). `descriptors` are what `describe_parameters`
/// tells of each declared parameter; `check` is the node's validator.
pub fn serve(
    node: &mut Node,
    calls: mpsc::UnboundedSender<NodeCall>,
    descriptors: Vec<ParameterDescriptor>,
    check: Check,
) -> Result<Vec<tokio::task::JoinHandle<()>>, String> {
    use super::service::serve;
    let descriptors: Arc<BTreeMap<String, ParameterDescriptor>> = Arc::new(
        descriptors
            .into_iter()
            .map(|d| (d.name.clone(), d))
            .collect(),
    );
    let mut tasks = Vec::new();
    let c = calls.clone();
    tasks.push(serve(
        node,
        "list_parameters",
        "rcl_interfaces/srv/ListParameters",
        move |req: ListParametersRequest| {
            let c = c.clone();
            async move {
                let names = on_node(&c, |n| n.list_parameters())
                    .await
                    .unwrap_or_default();
                ListParametersResponse {
                    result: list(&names, &req.prefixes, req.depth),
                }
            }
        },
    )?);
    let c = calls.clone();
    let d = descriptors.clone();
    tasks.push(serve(
        node,
        "describe_parameters",
        "rcl_interfaces/srv/DescribeParameters",
        move |req: DescribeParametersRequest| {
            let (c, d) = (c.clone(), d.clone());
            async move {
                let values = on_node(&c, move |n| {
                    req.names
                        .iter()
                        .map(|name| {
                            raw::ParameterDescriptor::from(describe(
                                &d,
                                name,
                                n.get_parameter(name),
                            ))
                        })
                        .collect()
                })
                .await
                .unwrap_or_default();
                DescribeParametersResponse { values }
            }
        },
    )?);
    let c = calls.clone();
    tasks.push(serve(
        node,
        "get_parameters",
        "rcl_interfaces/srv/GetParameters",
        move |req: GetParametersRequest| {
            let c = c.clone();
            async move {
                let values = on_node(&c, move |n| {
                    req.names
                        .iter()
                        .map(|name| {
                            raw::ParameterValue::from(
                                n.get_parameter(name).unwrap_or(ParameterValue::NotSet),
                            )
                        })
                        .collect()
                })
                .await
                .unwrap_or_default();
                GetParametersResponse { values }
            }
        },
    )?);
    let c = calls.clone();
    tasks.push(serve(
        node,
        "get_parameter_types",
        "rcl_interfaces/srv/GetParameterTypes",
        move |req: GetParameterTypesRequest| {
            let c = c.clone();
            async move {
                let values = on_node(&c, move |n| {
                    req.names
                        .iter()
                        .map(|name| {
                            ParameterValue::to_parameter_type_raw(
                                &n.get_parameter(name).unwrap_or(ParameterValue::NotSet),
                            )
                        })
                        .collect()
                })
                .await
                .unwrap_or_default();
                GetParameterTypesResponse { values }
            }
        },
    )?);
    let c = calls.clone();
    tasks.push(serve(
        node,
        "set_parameters",
        "rcl_interfaces/srv/SetParameters",
        move |req: SetParametersRequest| {
            let c = c.clone();
            async move {
                let n_params = req.parameter.len();
                let results = on_node(&c, move |n| {
                    req.parameter
                        .into_iter()
                        .map(Parameter::from)
                        .map(|Parameter { name, value }| result(n.set_parameter(&name, value)))
                        .collect()
                })
                .await
                .unwrap_or_else(|| {
                    (0..n_params)
                        .map(|_| result(Err("the node is shutting down".into())))
                        .collect()
                });
                SetParametersResponse { results }
            }
        },
    )?);
    let c = calls;
    tasks.push(serve(
        node,
        "set_parameters_atomically",
        "rcl_interfaces/srv/SetParametersAtomically",
        move |req: SetParametersRequest| {
            let (c, check) = (c.clone(), check.clone());
            async move {
                let r = on_node(&c, move |n| {
                    let params: Vec<Parameter> =
                        req.parameter.into_iter().map(Parameter::from).collect();
                    if let Some(why) = params
                        .iter()
                        .find_map(|p| refusal(n, &check, &p.name, &p.value))
                    {
                        return Err(why);
                    }
                    for Parameter { name, value } in params {
                        n.set_parameter(&name, value)?;
                    }
                    Ok(())
                })
                .await
                .unwrap_or_else(|| Err("the node is shutting down".into()));
                SetParametersAtomicallyResponse { result: result(r) }
            }
        },
    )?);
    Ok(tasks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listing_follows_rclcpps_prefix_and_depth_rules() {
        let names: Vec<String> = ["a", "b.c", "b.d.e", "time_scale"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let all = list(&names, &[], 0);
        assert_eq!(all.names, names);
        assert_eq!(all.prefixes, ["b", "b.d"]);
        assert_eq!(list(&names, &[], 1).names, ["a", "time_scale"]);
        // rclcpp counts the separator after the prefix too: depth 1 under `b` is empty.
        assert!(list(&names, &["b".into()], 1).names.is_empty());
        let under_b = list(&names, &["b".into()], 2);
        assert_eq!(under_b.names, ["b.c"]);
        assert_eq!(under_b.prefixes, ["b"]);
        assert_eq!(list(&names, &["b".into()], 0).names, ["b.c", "b.d.e"]);
    }

    #[test]
    fn descriptors_take_the_values_type_and_unknown_names_are_said_so() {
        let d: BTreeMap<String, ParameterDescriptor> = super::super::params::descriptors()
            .into_iter()
            .map(|d| (d.name.clone(), d))
            .collect();
        let got = describe(&d, "time_scale", Some(ParameterValue::Double(1.0)));
        assert_eq!(got.param_type as u8, 3);
        assert!(got.description.starts_with("pacing"));
        let unknown = describe(&d, "nope", None);
        assert_eq!(unknown.description, "unknown parameter");
    }
}
