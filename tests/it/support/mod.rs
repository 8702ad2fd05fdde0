//! What the integration tests share: the DDS rig (a node in this process or as a child, a peer,
//! domain ids handed out once each, matched endpoints), the node binary as a child process,
//! fixtures read from the project's files, the mutators of the fuzz campaigns, and the bag
//! tests' String topic, bag writer and foreign reader.

pub mod bags;
pub mod cyclone;
pub mod dds;
pub mod fastdds;
pub mod fixtures;
pub mod mutate;
pub mod process;
