//! The coordinator: the REST server and the campaign scheduler.
