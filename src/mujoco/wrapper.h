// Everything bindgen sees: MuJoCo's public API and the harness's error-guard shim.
#include <mujoco/mujoco.h>
#include "shim.h"
