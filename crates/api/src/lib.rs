//! Request and response types shared by the coordinator, the worker and the command line.
