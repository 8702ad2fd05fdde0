//! How the node serves a service: [`serve`] answers each request in the request/reply mapping
//! its client used, so one server answers every Tier-1 DDS rmw of Jazzy on the same pair of
//! topics (`rq/<service>Request`, `rr/<service>Reply`, types `pkg::srv::dds_::Type_Request_` /
//! `_Response_`, which both rmws name alike):
//!
//! - rmw_fastrtps_cpp (and rmw_connextdds): the payload is the bare request; the request's
//!   identity travels as DDS sample identity (the client puts its reply reader's GUID in the
//!   request's related sample identity). The reply is the bare response, sent with the
//!   related sample identity of the request.
//! - rmw_cyclonedds_cpp: the payload starts with a request header, `cdds_request_header_t`
//!   (`uint64_t guid`, the client's request writer instance handle, then `int64_t seq`, the
//!   request's sequence number; rmw_cyclonedds_cpp `serdata.hpp`, serialized in the payload's
//!   byte order ahead of the request by `serialize_into_serdata_rmw`). The reply carries the
//!   same header ahead of the response; the client keeps a reply only if its `guid` is its own.
//!
//! The mapping is read from each request's payload: the bare request must decode and fill the
//! payload (up to 3 bytes of CDR end padding); otherwise a 16-byte header followed by a request
//! that fills the rest is the Cyclone form. The two cannot both fit a request from either rmw
//! (a header read as the start of a request gives a sequence length or string length from the
//! high half of a 64-bit instance handle, and a bare request cannot leave exactly one request
//! after 16 bytes), and a request that fits neither is dropped (it has nothing to answer).
//!
//! On top of ros2-client, whose servers hold one mapping: the server is its `Enhanced` one
//! (sample identities, as before) carrying undecoded payloads ([`Raw`]), decoded and encoded
//! here. For services whose DDS type names ros2-client's `create_server` cannot make (an
//! action's `send_goal` and `get_result`), [`Endpoints`] is the same pair made by the node,
//! taking requests and sending replies for a caller that keeps its own state (the action).

use futures::StreamExt;
use ros2_client::{Message, Name, Node, ServiceMapping, ServiceTypeName};
use serde::de::{DeserializeOwned, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::future::Future;

/// The length of rmw_cyclonedds_cpp's request header (`cdds_request_header_t`), bytes.
pub const CYCLONE_HEADER_LEN: usize = 16;

/// Largest end padding a CDR payload carries (to a multiple of 4 bytes).
const MAX_PADDING: usize = 3;

/// A service payload as it is on the wire (after the encapsulation header), with its byte
/// order: what ros2-client's server hands over and sends.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Raw {
    pub bytes: Vec<u8>,
    pub big_endian: bool,
}

impl Message for Raw {}

/// Written as the bytes themselves (a CDR tuple of octets has no length).
impl Serialize for Raw {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(self.bytes.len())?;
        for b in &self.bytes {
            t.serialize_element(b)?;
        }
        t.end()
    }
}

/// Read as every byte left in the payload: octet after octet until the input ends. The byte
/// order is the deserializer's (cdr-encoding's deserializer names it in its type).
impl<'de> Deserialize<'de> for Raw {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Rest;
        impl<'de> Visitor<'de> for Rest {
            type Value = Vec<u8>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("the payload's bytes")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<u8>, A::Error> {
                let mut out = Vec::new();
                // The end of the input is the end of the payload.
                while let Ok(Some(b)) = seq.next_element::<u8>() {
                    out.push(b);
                }
                Ok(out)
            }
        }
        let big_endian = std::any::type_name::<D>().contains("BigEndian");
        let bytes = d.deserialize_tuple(usize::MAX, Rest)?;
        Ok(Raw { bytes, big_endian })
    }
}

/// The request/reply mapping a request came in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Framing {
    /// The bare request (rmw_fastrtps_cpp, rmw_connextdds): identity in the sample identity.
    Plain,
    /// rmw_cyclonedds_cpp's request header ahead of the request.
    Cyclone { guid: u64, seq: i64 },
}

impl Framing {
    /// The rmw whose mapping this is (for logs).
    pub fn rmw(self) -> &'static str {
        match self {
            Framing::Plain => "sample identity (rmw_fastrtps_cpp)",
            Framing::Cyclone { .. } => "request header (rmw_cyclonedds_cpp)",
        }
    }
}

fn decode_exact<R: DeserializeOwned>(bytes: &[u8], big_endian: bool) -> Result<R, String> {
    let r = if big_endian {
        cdr_encoding::from_bytes::<R, byteorder::BigEndian>(bytes)
    } else {
        cdr_encoding::from_bytes::<R, byteorder::LittleEndian>(bytes)
    };
    match r {
        Ok((v, used)) if bytes.len() - used.min(bytes.len()) <= MAX_PADDING => Ok(v),
        Ok((_, used)) => Err(format!(
            "{} bytes left after the request ({used} of {})",
            bytes.len() - used,
            bytes.len()
        )),
        Err(e) => Err(e.to_string()),
    }
}

/// The request in `raw` and the mapping it came in (see the module doc).
pub fn decode_request<R: DeserializeOwned>(raw: &Raw) -> Result<(Framing, R), String> {
    let plain = match decode_exact::<R>(&raw.bytes, raw.big_endian) {
        Ok(r) => return Ok((Framing::Plain, r)),
        Err(e) => e,
    };
    if raw.bytes.len() >= CYCLONE_HEADER_LEN {
        let (h, body) = raw.bytes.split_at(CYCLONE_HEADER_LEN);
        let word = |b: &[u8]| {
            let a: [u8; 8] = b.try_into().unwrap_or_default();
            if raw.big_endian {
                u64::from_be_bytes(a)
            } else {
                u64::from_le_bytes(a)
            }
        };
        if let Ok(r) = decode_exact::<R>(body, raw.big_endian) {
            return Ok((
                Framing::Cyclone {
                    guid: word(&h[..8]),
                    seq: word(&h[8..]) as i64,
                },
                r,
            ));
        }
    }
    Err(format!(
        "neither a bare request ({plain}) nor one behind a {CYCLONE_HEADER_LEN}-byte request \
         header"
    ))
}

/// The reply to a request that came in `framing`: little-endian CDR, behind the request's
/// header for rmw_cyclonedds_cpp.
pub fn encode_reply<T: Serialize>(framing: Framing, resp: &T) -> Result<Raw, String> {
    #[derive(Serialize)]
    struct WithHeader<'a, T> {
        guid: u64,
        seq: i64,
        body: &'a T,
    }
    let mut out = Vec::new();
    let r = match framing {
        Framing::Plain => cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(&mut out, resp),
        Framing::Cyclone { guid, seq } => cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(
            &mut out,
            &WithHeader {
                guid,
                seq,
                body: resp,
            },
        ),
    };
    r.map_err(|e| e.to_string())?;
    Ok(Raw {
        bytes: out,
        big_endian: false,
    })
}

/// Serve `service` (`pkg/srv/Type`) under the node's name (`~/<relative>`) on a task of its own
/// until the node drops: each request is answered by `answer`, in the mapping it came in.
pub fn serve<Req, Resp, F, Fut>(
    node: &mut Node,
    relative: &str,
    service: &str,
    answer: F,
) -> Result<tokio::task::JoinHandle<()>, String>
where
    Req: DeserializeOwned + Send + 'static,
    Resp: Serialize + Send + 'static,
    F: Fn(Req) -> Fut + Send + 'static,
    Fut: Future<Output = Resp> + Send,
{
    let mut parts = service.split('/');
    let (Some(pkg), Some("srv"), Some(ty), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(format!(
            "'{service}' is not a service type name (pkg/srv/Type)"
        ));
    };
    let name = Name::new(&node.fully_qualified_name(), relative).map_err(|e| e.to_string())?;
    let server = node
        .create_server::<Raw, Raw>(
            ServiceMapping::Enhanced,
            &name,
            &ServiceTypeName::new(pkg, ty),
            super::qos::services(),
            super::qos::services(),
        )
        .map_err(|e| format!("~/{relative}: {e}"))?;
    Ok(tokio::spawn(async move {
        let requests = server.receive_request_stream();
        futures::pin_mut!(requests);
        while let Some(r) = requests.next().await {
            // An undecodable request has nothing to answer.
            let Ok((id, raw)) = r else { continue };
            let Ok((framing, req)) = decode_request::<Req>(&raw) else {
                continue;
            };
            let resp = answer(req).await;
            if let Ok(reply) = encode_reply(framing, &resp) {
                let _ = server.async_send_response(id, reply).await;
            }
        }
    }))
}

/// The id a reply goes back under: the request's sample identity as rmw_fastrtps_cpp's client
/// sets it (its related sample identity; the request's own identity when it has none, and the
/// request's sequence number where the client left it unknown), as ros2-client's `Enhanced`
/// server takes it.
fn request_id(mi: &ros2_client::MessageInfo) -> ros2_client::RmwRequestId {
    let mut id = mi
        .related_request_id()
        .unwrap_or(ros2_client::RmwRequestId {
            writer_gid: mi.publisher_gid(),
            sequence_number: mi.sequence_number(),
        });
    if id.sequence_number == i64::from(rustdds::SequenceNumber::UNKNOWN) {
        id.sequence_number = mi.sequence_number();
    }
    id
}

/// One request as taken by an [`Endpoints`] service: where its reply goes, the mapping it came
/// in, and its payload.
#[derive(Debug, Clone)]
pub struct Incoming {
    pub id: ros2_client::RmwRequestId,
    pub raw: Raw,
}

/// A service whose endpoints the node makes itself, for services whose DDS type names
/// ros2-client's `create_server` cannot name (an action's `send_goal` and `get_result`, types
/// `pkg::action::dds_::Type_SendGoal_Request_` ...): the request reader is the node's (so the
/// graph lists the server under the node), the reply writer is RustDDS's, which writes the
/// related sample identity the rmw_fastrtps_cpp client matches its replies by. Both carry the
/// type hash of the service type in USER_DATA, as every endpoint of the node does.
pub struct Endpoints {
    requests: ros2_client::Subscription<Raw>,
    replies: rustdds::no_key::DataWriter<Raw, rustdds::CDRSerializerAdapter<Raw>>,
    /// The readers `replies` has matched (from its statuses, see `wait_for_client`).
    matched_readers: std::sync::Mutex<std::collections::HashSet<rustdds::GUID>>,
    /// `~/<relative>` (for logs).
    pub name: String,
}

impl Endpoints {
    /// The endpoints of service `<node>/<relative>` with DDS type names `request_type` and
    /// `reply_type`, on the node's participant.
    pub fn new(
        node: &mut Node,
        participant: &rustdds::DomainParticipant,
        relative: &str,
        request_type: &str,
        reply_type: &str,
    ) -> Result<Self, String> {
        let fqn = node.fully_qualified_name();
        let base = format!("{}/{relative}", fqn.trim_end_matches('/'));
        let qos = super::qos::services();
        let dds_qos: rustdds::QosPolicies = (&qos).into();
        let err = |e: rustdds::dds::CreateError| format!("~/{relative}: {e}");
        let rq = participant
            .create_topic(
                format!("rq{base}Request"),
                request_type.to_string(),
                &dds_qos,
                rustdds::TopicKind::NoKey,
            )
            .map_err(err)?;
        let rr = participant
            .create_topic(
                format!("rr{base}Reply"),
                reply_type.to_string(),
                &dds_qos,
                rustdds::TopicKind::NoKey,
            )
            .map_err(err)?;
        let requests = node
            .create_subscription::<Raw>(&rq, Some(qos.clone()))
            .map_err(|e| format!("~/{relative}: {e:?}"))?;
        let writer_qos = match crate::msgs::type_hash_of_dds_name(reply_type) {
            Some(hash) => dds_qos.with_user_data(ros2_client::dds::type_hash_user_data(hash)),
            None => dds_qos,
        };
        let replies = participant
            .create_publisher(&writer_qos)
            .and_then(|p| p.create_datawriter_no_key(&rr, Some(writer_qos.clone())))
            .map_err(err)?;
        Ok(Endpoints {
            requests,
            replies,
            matched_readers: Default::default(),
            name: format!("~/{relative}"),
        })
    }

    /// The next request (an unreadable sample is skipped: it has nothing to answer).
    pub async fn next(&self) -> Incoming {
        loop {
            if let Ok((raw, mi)) = self.requests.async_take().await {
                return Incoming {
                    id: request_id(&mi),
                    raw,
                };
            }
        }
    }

    /// Answer request `id`, which came in `framing`, with `resp`. The reply is volatile: a
    /// client that sends its request as soon as it sees the server may do so before this
    /// writer has discovered the client's reply reader, so the reply first waits (at most
    /// [`REPLY_MATCH_WAIT`]) for a matched reader of the requesting participant, as
    /// rmw_fastrtps_cpp's service does for its responses.
    pub async fn reply<T: Serialize>(
        &self,
        id: ros2_client::RmwRequestId,
        framing: Framing,
        resp: &T,
    ) -> Result<(), String> {
        let raw = encode_reply(framing, resp)?;
        self.wait_for_client(&id).await;
        let options = rustdds::WriteOptionsBuilder::new()
            .source_timestamp(rustdds::Timestamp::now())
            .related_sample_identity(rustdds::rpc::SampleIdentity::from(id))
            .build();
        self.replies
            .async_write_with_options(raw, options)
            .await
            .map(|_| ())
            .map_err(|e| format!("{}: {e:?}", self.name))
    }
}

/// Longest a reply waits for its writer to match the requesting client's reply reader.
pub const REPLY_MATCH_WAIT: std::time::Duration = std::time::Duration::from_millis(500);

impl Endpoints {
    /// Wait until the reply writer has matched a reader of the participant that sent request
    /// `id` (its writer's GUID prefix), or [`REPLY_MATCH_WAIT`] has passed. The matched readers
    /// are followed from the writer's `PublicationMatched` statuses.
    async fn wait_for_client(&self, id: &ros2_client::RmwRequestId) {
        use rustdds::StatusEvented;
        let prefix = rustdds::GUID::from_bytes(id.writer_gid.to_bytes16()).prefix;
        let deadline = tokio::time::Instant::now() + REPLY_MATCH_WAIT;
        loop {
            {
                let mut matched = self
                    .matched_readers
                    .lock()
                    .unwrap_or_else(|e| e.into_inner());
                while let Some(status) = self.replies.try_recv_status() {
                    if let rustdds::dds::statusevents::DataWriterStatus::PublicationMatched {
                        current,
                        reader,
                        ..
                    } = status
                    {
                        if current.count_change() > 0 {
                            matched.insert(reader);
                        } else if current.count_change() < 0 {
                            matched.remove(&reader);
                        }
                    }
                }
                if matched.iter().any(|r| r.prefix == prefix) {
                    return;
                }
            }
            if tokio::time::Instant::now() >= deadline {
                return;
            }
            tokio::time::sleep(std::time::Duration::from_millis(2)).await;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::lifecycle_msgs::Transition;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct ChangeState {
        transition: Transition,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Names {
        names: Vec<String>,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Empty {
        structure_needs_at_least_one_member: u8,
    }

    fn le<T: Serialize>(v: &T) -> Vec<u8> {
        let mut out = Vec::new();
        cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(&mut out, v).unwrap();
        out
    }

    /// A payload as rmw_cyclonedds_cpp writes it: the header's two 64-bit words in the
    /// payload's byte order, then the request, padded to a multiple of 4.
    fn cyclone(guid: u64, seq: i64, body: &[u8]) -> Vec<u8> {
        let mut out = guid.to_le_bytes().to_vec();
        out.extend_from_slice(&seq.to_le_bytes());
        out.extend_from_slice(body);
        while !out.len().is_multiple_of(4) {
            out.push(0);
        }
        out
    }

    fn raw(bytes: Vec<u8>) -> Raw {
        Raw {
            bytes,
            big_endian: false,
        }
    }

    #[test]
    fn raw_payloads_read_every_byte_and_write_them_unchanged() {
        let bytes: Vec<u8> = (0..37).collect();
        let (back, used) =
            cdr_encoding::from_bytes::<Raw, byteorder::LittleEndian>(&bytes).unwrap();
        assert_eq!((back.bytes.as_slice(), used), (bytes.as_slice(), 37));
        assert!(!back.big_endian);
        let (be, _) = cdr_encoding::from_bytes::<Raw, byteorder::BigEndian>(&bytes).unwrap();
        assert!(be.big_endian);
        assert_eq!(le(&back), bytes);
    }

    #[test]
    fn each_mapping_is_recognised_and_answered_in_kind() {
        let req = ChangeState {
            transition: Transition {
                id: 1,
                label: "configure".into(),
            },
        };
        let body = le(&req);
        let (f, got) = decode_request::<ChangeState>(&raw(body.clone())).unwrap();
        assert_eq!((f, &got), (Framing::Plain, &req));
        let guid = 0x1122_3344_5566_7788;
        let (f, got) = decode_request::<ChangeState>(&raw(cyclone(guid, 7, &body))).unwrap();
        assert_eq!((f, &got), (Framing::Cyclone { guid, seq: 7 }, &req));
        // The reply echoes the header, then the response as CDR from offset 16.
        let reply = encode_reply(f, &true).unwrap();
        assert_eq!(&reply.bytes[..8], &guid.to_le_bytes());
        assert_eq!(&reply.bytes[8..16], &7i64.to_le_bytes());
        assert_eq!(&reply.bytes[16..], &[1]);
        assert_eq!(encode_reply(Framing::Plain, &true).unwrap().bytes, [1]);
    }

    #[test]
    fn empty_requests_and_sequences_are_told_apart() {
        let empty = le(&Empty {
            structure_needs_at_least_one_member: 0,
        });
        assert_eq!(
            decode_request::<Empty>(&raw(empty.clone())).unwrap().0,
            Framing::Plain
        );
        // Padded as a DDS payload is.
        let padded = [empty.clone(), vec![0, 0, 0]].concat();
        assert_eq!(
            decode_request::<Empty>(&raw(padded)).unwrap().0,
            Framing::Plain
        );
        let guid = 0x0123_4567_89ab_cdef;
        assert_eq!(
            decode_request::<Empty>(&raw(cyclone(guid, 3, &empty)))
                .unwrap()
                .0,
            Framing::Cyclone { guid, seq: 3 }
        );
        let names = le(&Names {
            names: vec!["time_scale".into(), "step".into()],
        });
        let (f, got) = decode_request::<Names>(&raw(cyclone(guid, 9, &names))).unwrap();
        assert_eq!(f, Framing::Cyclone { guid, seq: 9 });
        assert_eq!(got.names, ["time_scale", "step"]);
        assert!(decode_request::<Names>(&raw(vec![1, 2, 3])).is_err());
    }

    #[test]
    fn big_endian_headers_are_read_in_their_order_and_answered_little_endian() {
        let mut bytes = 5u64.to_be_bytes().to_vec();
        bytes.extend_from_slice(&2i64.to_be_bytes());
        bytes.extend_from_slice(&[0, 0, 0, 0]);
        let r = Raw {
            bytes,
            big_endian: true,
        };
        let (f, got) = decode_request::<Names>(&r).unwrap();
        assert_eq!(f, Framing::Cyclone { guid: 5, seq: 2 });
        assert!(got.names.is_empty());
        assert_eq!(
            &encode_reply(f, &0u8).unwrap().bytes[..8],
            &5u64.to_le_bytes()
        );
    }
}
