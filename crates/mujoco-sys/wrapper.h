/* The whole public MuJoCo C API; build.rs narrows it down with allowlists. */
#include <mujoco/mujoco.h>
