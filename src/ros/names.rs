//! ROS 2 names as rcl handles them: topic-name validation (`rcl_validate_topic_name`),
//! expansion to a fully qualified name (`rcl_expand_topic_name`: `~`, `{node}`, `{ns}`,
//! relative names under the node's namespace) and remapping (`rcl_remap_topic_name`,
//! `rcl_remap_node_name`, `rcl_remap_node_namespace`: the first matching rule wins).

/// What a remap rule renames.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RemapKind {
    /// `from:=to` for topics and services.
    Topic { from: String, to: String },
    /// `__node:=name` (or `__name:=name`).
    NodeName(String),
    /// `__ns:=/namespace`.
    Namespace(String),
}

/// One `-r` rule, optionally for one node only (`node:from:=to`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemapRule {
    pub node: Option<String>,
    pub kind: RemapKind,
}

/// Check a topic name (relative, absolute or `~`-private) against rcl's rules; the error says
/// which rule is broken and where.
pub fn validate_topic_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("a topic name must not be empty".into());
    }
    if name.ends_with('/') {
        return Err(format!("topic name '{name}' must not end with '/'"));
    }
    if name.contains("//") {
        return Err(format!("topic name '{name}' must not contain '//'"));
    }
    let mut depth = 0i32;
    for (i, c) in name.char_indices() {
        match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' | '/' => {}
            '~' => {
                if i != 0 || !(name.len() == 1 || name[1..].starts_with('/')) {
                    return Err(format!(
                        "topic name '{name}': '~' may only start the name, followed by '/'"
                    ));
                }
            }
            '{' => {
                depth += 1;
                if depth > 1 {
                    return Err(format!("topic name '{name}': nested '{{' at {i}"));
                }
            }
            '}' => {
                depth -= 1;
                if depth < 0 {
                    return Err(format!("topic name '{name}': unbalanced '}}' at {i}"));
                }
            }
            other => {
                return Err(format!(
                    "topic name '{name}': character '{other}' at {i} is not allowed \
                     (letters, digits, '_', '/', '~' and {{substitutions}} only)"
                ))
            }
        }
    }
    if depth != 0 {
        return Err(format!("topic name '{name}': unbalanced '{{'"));
    }
    for token in name.split('/') {
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(format!(
                "topic name '{name}': the name token '{token}' must not start with a digit"
            ));
        }
    }
    Ok(())
}

/// A node's fully qualified name from its namespace and name.
pub fn node_fqn(node_ns: &str, node_name: &str) -> String {
    if node_ns == "/" {
        format!("/{node_name}")
    } else {
        format!("{node_ns}/{node_name}")
    }
}

/// Expand a (valid) topic name to a fully qualified one for the node `node_name` in
/// `node_ns` (an absolute namespace).
pub fn expand_topic_name(name: &str, node_name: &str, node_ns: &str) -> Result<String, String> {
    validate_topic_name(name)?;
    let fqn = node_fqn(node_ns, node_name);
    let mut s = if name == "~" {
        fqn.clone()
    } else if let Some(rest) = name.strip_prefix("~/") {
        format!("{fqn}/{rest}")
    } else {
        name.to_string()
    };
    let ns_sub = if node_ns == "/" { "" } else { node_ns };
    s = s
        .replace("{node}", node_name)
        .replace("{namespace}", ns_sub)
        .replace("{ns}", ns_sub);
    if s.contains('{') {
        return Err(format!(
            "topic name '{name}': unknown substitution (only {{node}}, {{ns}}, {{namespace}})"
        ));
    }
    let out = if s.starts_with('/') {
        s
    } else if node_ns == "/" {
        format!("/{s}")
    } else {
        format!("{node_ns}/{s}")
    };
    let out = out.replace("//", "/");
    validate_topic_name(&out)?;
    Ok(out)
}

/// The node name after remapping: the first `__node`/`__name` rule (for this node or for all)
/// wins. `original` is the name the program gives the node.
pub fn remap_node_name(rules: &[RemapRule], original: &str) -> String {
    rules
        .iter()
        .find_map(|r| match (&r.kind, &r.node) {
            (RemapKind::NodeName(to), Some(n)) if n == original => Some(to.clone()),
            (RemapKind::NodeName(to), None) => Some(to.clone()),
            _ => None,
        })
        .unwrap_or_else(|| original.to_string())
}

/// The node namespace after remapping (first `__ns` rule for this node or for all).
pub fn remap_node_namespace(rules: &[RemapRule], original_name: &str, original_ns: &str) -> String {
    rules
        .iter()
        .find_map(|r| match (&r.kind, &r.node) {
            (RemapKind::Namespace(to), Some(n)) if n == original_name => Some(to.clone()),
            (RemapKind::Namespace(to), None) => Some(to.clone()),
            _ => None,
        })
        .unwrap_or_else(|| original_ns.to_string())
}

/// Resolve a topic name for a node: expand, then apply the first matching remap rule (its
/// match and replacement expanded for the same node).
pub fn resolve_topic_name(
    rules: &[RemapRule],
    name: &str,
    node_name: &str,
    node_ns: &str,
) -> Result<String, String> {
    let fqn = expand_topic_name(name, node_name, node_ns)?;
    for r in rules {
        let RemapKind::Topic { from, to } = &r.kind else {
            continue;
        };
        if r.node.as_deref().is_some_and(|n| n != node_name) {
            continue;
        }
        if expand_topic_name(from, node_name, node_ns)? == fqn {
            return expand_topic_name(to, node_name, node_ns);
        }
    }
    Ok(fqn)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topic(node: Option<&str>, from: &str, to: &str) -> RemapRule {
        RemapRule {
            node: node.map(str::to_string),
            kind: RemapKind::Topic {
                from: from.into(),
                to: to.into(),
            },
        }
    }

    #[test]
    fn validation_follows_rcl() {
        for ok in ["a", "/a", "a/b", "~", "~/a", "{node}/a", "_a", "a1/b_2"] {
            assert!(validate_topic_name(ok).is_ok(), "{ok}");
        }
        for (bad, why) in [
            ("", "empty"),
            ("a/", "end with"),
            ("a//b", "'//'"),
            ("1a", "digit"),
            ("a/1b", "digit"),
            ("a-b", "'-'"),
            ("a~", "'~'"),
            ("~a", "'~'"),
            ("{a", "unbalanced"),
            ("a}", "unbalanced"),
        ] {
            let e = validate_topic_name(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn expansion_follows_rcl() {
        assert_eq!(
            expand_topic_name("cap_pose", "n", "/").unwrap(),
            "/cap_pose"
        );
        assert_eq!(
            expand_topic_name("cap_pose", "n", "/sim").unwrap(),
            "/sim/cap_pose"
        );
        assert_eq!(expand_topic_name("/tf", "n", "/sim").unwrap(), "/tf");
        assert_eq!(expand_topic_name("~/x", "n", "/sim").unwrap(), "/sim/n/x");
        assert_eq!(expand_topic_name("~", "n", "/").unwrap(), "/n");
        assert_eq!(expand_topic_name("{node}/x", "n", "/a").unwrap(), "/a/n/x");
        assert_eq!(expand_topic_name("/{ns}/x", "n", "/a").unwrap(), "/a/x");
        assert!(expand_topic_name("{foo}/x", "n", "/").is_err());
    }

    #[test]
    fn first_matching_rule_wins_and_node_prefix_filters() {
        let rules = vec![
            topic(Some("other"), "cap_pose", "/wrong"),
            topic(None, "/sim/cap_pose", "pose_a"),
            topic(None, "cap_pose", "/pose_b"),
        ];
        assert_eq!(
            resolve_topic_name(&rules, "cap_pose", "nosecap", "/sim").unwrap(),
            "/sim/pose_a"
        );
        assert_eq!(
            resolve_topic_name(&rules, "cap_pose", "other", "/").unwrap(),
            "/wrong"
        );
        assert_eq!(
            resolve_topic_name(&rules, "cap_state", "nosecap", "/sim").unwrap(),
            "/sim/cap_state"
        );
    }

    #[test]
    fn node_name_and_namespace_remaps() {
        let rules = vec![
            RemapRule {
                node: Some("other".into()),
                kind: RemapKind::NodeName("x".into()),
            },
            RemapRule {
                node: None,
                kind: RemapKind::NodeName("cap".into()),
            },
            RemapRule {
                node: None,
                kind: RemapKind::NodeName("later".into()),
            },
            RemapRule {
                node: Some("nosecap".into()),
                kind: RemapKind::Namespace("/sim".into()),
            },
        ];
        assert_eq!(remap_node_name(&rules, "nosecap"), "cap");
        assert_eq!(remap_node_name(&rules, "other"), "x");
        assert_eq!(remap_node_namespace(&rules, "nosecap", "/"), "/sim");
        assert_eq!(remap_node_namespace(&rules, "other", "/"), "/");
    }
}
