// The tars-calib commands; each takes the arguments after its name and
// returns the exit code (docs/calibration.md).
#pragma once

namespace tars::calib
{

int cmd_stereo(int argc, char **argv);
int cmd_import(int argc, char **argv);
int cmd_register(int argc, char **argv);

} // namespace tars::calib
