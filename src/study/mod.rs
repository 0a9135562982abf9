//! Studies built on the models, the frequency response and the controller: the placement
//! advisor ([`advise`]) that answers "where do I bolt the specimen, and where does the control
//! accelerometer go?" (thesis §1.3, §6.5, §7.2).

pub mod advise;
