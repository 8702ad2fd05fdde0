//! DDS Security (feature `security`: RustDDS's built-in authentication, access control and
//! cryptography plugins): with credentials laid out as an SROS2 keystore, a participant without
//! credentials, or with credentials from another CA, cannot inject a separation command into a
//! secured node, while a participant of the keystore is answered; a participant whose
//! permissions deny `rt/separation_command` cannot even create the writer.
//!
//! The keystore is made here with the OpenSSL command line, as `ros2 security create_keystore`
//! and `create_enclave` lay it out: one CA playing identity and permissions CA
//! (`identity_ca.cert.pem`, `permissions_ca.cert.pem`), `governance.p7s` and `permissions.p7s`
//! signed with S/MIME, and per enclave `enclaves/<name>/{cert.pem,key.pem,permissions.p7s,...}`.
//! See docs/security.md. The governance's protection kinds can be changed for an experiment
//! with `NOSECAP_TEST_{RTPS,METADATA,DATA}_PROTECTION` (NONE, SIGN, ENCRYPT).
//!
//! Run: `unshare -n sh -c 'ip link set lo up; ip link set lo multicast on;
//! ip route add 224.0.0.0/4 dev lo; cargo test --features security --test it hardening_security:: -- --include-ignored'`.

use crate::support::dds::*;
use nosecap::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use nosecap::ros::dds::DdsEnv;
use ros2_client::qos::Durability;
use ros2_client::{Context, Subscription};
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const GOVERNANCE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>RTPS_KIND</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>META_KIND</metadata_protection_kind>
          <data_protection_kind>DATA_KIND</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#;

/// The permissions of enclave `name` (subject `CN=<name>`): `deny_publish` topics first (the
/// first matching rule decides), then everything allowed.
fn permissions(name: &str, deny_publish: &[&str]) -> String {
    let deny = if deny_publish.is_empty() {
        String::new()
    } else {
        let topics: String = deny_publish
            .iter()
            .map(|t| format!("<topic>{t}</topic>"))
            .collect();
        format!(
            "<deny_rule><domains><id_range><min>0</min><max>230</max></id_range></domains>\
             <publish><topics>{topics}</topics></publish></deny_rule>"
        )
    };
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{name}">
      <subject_name>CN={name}</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2100-01-01T00:00:00</not_after></validity>
      {deny}
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#
    )
}

fn openssl(dir: &Path, args: &[&str]) {
    let o = Command::new("openssl")
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the openssl command line is needed to make test credentials");
    assert!(
        o.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A keystore (CA, governance) under `root`, as `ros2 security create_keystore` makes it.
struct Keystore {
    root: PathBuf,
    serial: u32,
}

impl Keystore {
    fn create(root: &Path, ca_name: &str) -> Self {
        for d in ["public", "private", "enclaves"] {
            std::fs::create_dir_all(root.join(d)).unwrap();
        }
        openssl(
            root,
            &["ecparam", "-name", "prime256v1", "-out", "private/ec.pem"],
        );
        let subj = format!("/CN={ca_name}");
        openssl(
            root,
            &[
                "req",
                "-x509",
                "-newkey",
                "ec:private/ec.pem",
                "-nodes",
                "-sha256",
                "-days",
                "3650",
                "-keyout",
                "private/ca.key.pem",
                "-out",
                "public/ca.cert.pem",
                "-subj",
                &subj,
            ],
        );
        // The protection kinds (see docs/security.md for what RustDDS 0.15.1 does with each):
        // the whole RTPS message encrypted with the participant's key by default.
        let kind = |v: &str, d: &str| std::env::var(v).unwrap_or_else(|_| d.to_string());
        let gov = GOVERNANCE
            .replace(
                "RTPS_KIND",
                &kind("NOSECAP_TEST_RTPS_PROTECTION", "ENCRYPT"),
            )
            .replace(
                "META_KIND",
                &kind("NOSECAP_TEST_METADATA_PROTECTION", "NONE"),
            )
            .replace("DATA_KIND", &kind("NOSECAP_TEST_DATA_PROTECTION", "NONE"));
        std::fs::write(root.join("private/governance.xml"), gov).unwrap();
        let ks = Self {
            root: root.to_path_buf(),
            serial: 1,
        };
        ks.sign("private/governance.xml", "public/governance.p7s");
        ks
    }

    /// S/MIME-sign `input` with the CA (`openssl smime -sign -text`, as SROS2 does).
    fn sign(&self, input: &str, output: &str) {
        openssl(
            &self.root,
            &[
                "smime",
                "-sign",
                "-text",
                "-in",
                input,
                "-out",
                output,
                "-signer",
                "public/ca.cert.pem",
                "-inkey",
                "private/ca.key.pem",
            ],
        );
    }

    /// `ros2 security create_enclave`: key, certificate (subject `CN=<name>`), permissions.
    fn enclave(&mut self, name: &str, deny_publish: &[&str]) -> PathBuf {
        let rel = format!("enclaves{name}");
        let dir = self.root.join(&rel);
        std::fs::create_dir_all(&dir).unwrap();
        // `-subj` separates attributes by '/': escape the enclave's.
        let subj = format!("/CN={}", name.replace('/', "\\/"));
        openssl(
            &self.root,
            &[
                "req",
                "-newkey",
                "ec:private/ec.pem",
                "-nodes",
                "-sha256",
                "-keyout",
                &format!("{rel}/key.pem"),
                "-out",
                &format!("{rel}/req.pem"),
                "-subj",
                &subj,
            ],
        );
        self.serial += 1;
        openssl(
            &self.root,
            &[
                "x509",
                "-req",
                "-sha256",
                "-days",
                "3650",
                "-in",
                &format!("{rel}/req.pem"),
                "-CA",
                "public/ca.cert.pem",
                "-CAkey",
                "private/ca.key.pem",
                "-set_serial",
                &self.serial.to_string(),
                "-out",
                &format!("{rel}/cert.pem"),
            ],
        );
        std::fs::write(dir.join("permissions.xml"), permissions(name, deny_publish)).unwrap();
        self.sign(
            &format!("{rel}/permissions.xml"),
            &format!("{rel}/permissions.p7s"),
        );
        for f in ["identity_ca.cert.pem", "permissions_ca.cert.pem"] {
            std::fs::copy(self.root.join("public/ca.cert.pem"), dir.join(f)).unwrap();
        }
        std::fs::copy(
            self.root.join("public/governance.p7s"),
            dir.join("governance.p7s"),
        )
        .unwrap();
        dir
    }
}

/// The enclave directory rcl uses: `$ROS_SECURITY_KEYSTORE/enclaves/<enclave>`, the enclave
/// being `ROS_SECURITY_ENCLAVE_OVERRIDE` if set, else `--enclave`, else `/`.
fn secure_root(keystore: &Path, enclave: &str) -> PathBuf {
    keystore
        .join("enclaves")
        .join(enclave.trim_start_matches('/'))
}

/// A loopback-only participant with the credentials of `enclave_dir`.
fn secure_context(domain: u16, enclave_dir: &Path) -> Result<Context, String> {
    DdsEnv::localhost(domain)
        .secure_context(enclave_dir)
        .map_err(|e| e.to_string())
}

/// The messages `sub` receives within `window` (none is fine).
async fn collect_for<T: DeserializeOwned + Clone + 'static>(
    sub: &Subscription<T>,
    window: Duration,
) -> Vec<T> {
    use futures::StreamExt;
    let mut got = Vec::new();
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    let deadline = tokio::time::Instant::now() + window;
    while let Ok(Some(m)) = tokio::time::timeout_at(deadline, stream.next()).await {
        if let Ok((m, _)) = m {
            got.push(m);
        }
    }
    got
}

/// An intruder publishes a booster state and command `id` for `window` and is never matched
/// nor answered; returns how many of its writes went out.
async fn intrude(mut intruder: Peer, id: u32, window: Duration) -> u32 {
    let booster = intruder
        .try_publisher::<BoosterState>("/booster_state", best_effort(10))
        .expect("an intruder may create local writers");
    let commands = intruder
        .try_publisher::<SeparationCommand>(
            "/separation_command",
            reliable(10, Durability::Volatile),
        )
        .expect("an intruder may create local writers");
    let status = intruder.subscription::<ClearanceStatus>(
        "/clearance_status",
        reliable(10, Durability::TransientLocal),
    );
    let deadline = tokio::time::Instant::now() + window;
    let mut sent = 0;
    while tokio::time::Instant::now() < deadline {
        let _ = booster.publish(run0464_booster());
        let _ = commands.publish(run0464_command(id, true));
        sent += 1;
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(
        commands.get_subscription_count(&intruder.node),
        0,
        "the secured node's reader matched an intruder's writer"
    );
    let seen = collect_for(&status, Duration::from_millis(200)).await;
    assert!(
        seen.is_empty(),
        "an intruder read the secured node's status: {seen:?}"
    );
    sent
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn only_keystore_participants_can_command_a_secured_node() {
    require_netns();
    let domain = domain();
    if std::env::var("RUST_LOG").is_ok() {
        let _ = tracing_subscriber::fmt()
            .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
            .with_writer(std::io::stderr)
            .try_init();
    }
    let tmp = tempfile::tempdir().unwrap();
    let store = tmp.path().join("keystore");
    let mut ks = Keystore::create(&store, "nosecap test keystore CA");
    ks.enclave("/nosecap", &[]);
    ks.enclave("/operator", &[]);
    ks.enclave("/observer", &["rt/separation_command"]);
    // Another CA that issues the same enclave names.
    let rogue_store = tmp.path().join("rogue");
    let mut rogue = Keystore::create(&rogue_store, "rogue CA");
    rogue.enclave("/operator", &[]);

    // The node on a participant with the /nosecap enclave's credentials.
    let ctx = secure_context(domain, &secure_root(&store, "/nosecap"))
        .expect("a participant with the keystore's credentials");
    let node = start_node_on(ctx, setup(&["--ros-args", "-p", "time_scale:=0.0"]));

    // The operator, of the same keystore, is answered.
    let mut op = Peer::on(
        secure_context(domain, &secure_root(&store, "/operator")).unwrap(),
        "operator",
    );
    let booster = op
        .try_publisher::<BoosterState>("/booster_state", best_effort(10))
        .unwrap();
    let commands = op
        .try_publisher::<SeparationCommand>(
            "/separation_command",
            reliable(10, Durability::Volatile),
        )
        .unwrap();
    let status = op.subscription::<ClearanceStatus>(
        "/clearance_status",
        reliable(100, Durability::TransientLocal),
    );
    op.wait_matched(&commands, "separation_command (secured)")
        .await;
    op.wait_matched(&booster, "booster_state (secured)").await;
    op.wait_publisher(&status, "clearance_status (secured)")
        .await;
    // Data written before the endpoints' keys are exchanged is dropped by the receiver (a
    // best-effort booster state is lost; a reliable sample is repaired): keep the booster
    // state coming, and command only once the node's status (transient local) has arrived.
    let booster_task = tokio::spawn(async move {
        loop {
            let _ = booster.publish(run0464_booster());
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    });
    let idle = collect_until(&status, Duration::from_secs(30), |s| !s.is_empty()).await;
    assert_eq!(idle[0].phase, ClearanceStatus::IDLE, "{idle:?}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    commands.publish(run0464_command(1, true)).unwrap();
    let st = collect_until(&status, Duration::from_secs(30), |s| {
        s.iter()
            .any(|m| m.command_id == 1 && m.phase == ClearanceStatus::CLEARED)
    })
    .await;
    assert!(st.iter().any(|m| m.command_id == 1));

    // A participant without credentials, and one with another CA's credentials, publish for
    // a few seconds each: never matched, never answered.
    let plain = Peer::on(DdsEnv::localhost(domain).context().unwrap(), "intruder");
    let sent_plain = intrude(plain, 2, Duration::from_secs(4)).await;
    let rogue_ctx = secure_context(domain, &secure_root(&rogue_store, "/operator"))
        .expect("the rogue's own credentials are valid for its own CA");
    let sent_rogue = intrude(Peer::on(rogue_ctx, "rogue"), 3, Duration::from_secs(4)).await;
    assert!(sent_plain > 10 && sent_rogue > 10);

    // An enclave of the keystore whose permissions deny the command topic cannot create the
    // writer at all.
    let mut observer = Peer::on(
        secure_context(domain, &secure_root(&store, "/observer")).unwrap(),
        "observer",
    );
    let e = observer
        .try_publisher::<SeparationCommand>(
            "/separation_command",
            reliable(10, Durability::Volatile),
        )
        .err()
        .expect("the observer's permissions deny publishing rt/separation_command");
    assert!(e.contains("security") || e.contains("not allowed"), "{e}");
    assert!(observer
        .try_publisher::<BoosterState>("/booster_state", best_effort(10))
        .is_ok());

    // Nothing the intruders sent reached the node; the operator is still answered.
    let after = collect_for(&status, Duration::from_millis(500)).await;
    assert!(
        st.iter()
            .chain(&after)
            .all(|m| m.command_id != 2 && m.command_id != 3),
        "an intruder's command was handled: {after:?}"
    );
    commands.publish(run0464_command(4, false)).unwrap();
    let st = collect_until(&status, Duration::from_secs(30), |s| {
        s.iter()
            .any(|m| m.command_id == 4 && m.phase == ClearanceStatus::CONTACT)
    })
    .await;
    assert!(st.iter().all(|m| m.command_id != 2 && m.command_id != 3));

    booster_task.abort();
    node.stop().await;
}

/// Credentials that do not verify are refused when the participant is created, with a reason.
#[test]
fn broken_credentials_are_refused_at_start() {
    let tmp = tempfile::tempdir().unwrap();
    let store = tmp.path().join("keystore");
    let mut ks = Keystore::create(&store, "nosecap test keystore CA");
    let dir = ks.enclave("/nosecap", &[]);
    // Permissions signed by another CA.
    let other = tmp.path().join("other");
    let mut o = Keystore::create(&other, "other CA");
    let odir = o.enclave("/nosecap", &[]);
    std::fs::copy(odir.join("permissions.p7s"), dir.join("permissions.p7s")).unwrap();
    let e = secure_context(0, &dir).err().expect("refused");
    assert!(!e.is_empty());
    eprintln!("permissions of another CA: {e}");
    // A missing file.
    std::fs::remove_file(dir.join("key.pem")).unwrap();
    let e = secure_context(0, &dir).err().expect("refused");
    eprintln!("no key: {e}");
}
