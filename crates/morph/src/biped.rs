//! Box2D body specs of the BipedalWalker generated from leg width and height.
//! (Filled in by the Box2D work, issue 4.)
