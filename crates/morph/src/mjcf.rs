//! MJCF text for Ant and Walker2d bodies generated from their two leg parameters.
//! (Filled in by the MuJoCo work, issue 3.)
