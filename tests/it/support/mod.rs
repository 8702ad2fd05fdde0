//! What the integration tests share: the DDS rig (a node in this process or as a child, a peer,
//! domain ids handed out once each, matched endpoints), the node binary as a child process,
//! fixtures read from the project's files, and the mutators of the fuzz campaigns.

pub mod dds;
pub mod fixtures;
pub mod mutate;
pub mod process;
