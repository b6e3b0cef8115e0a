// The `colibri` command line: subcommands over the libraries (README's command table).
#pragma once

#include "colibri/flight/runtime.hpp"

namespace colibri::apps {

/// Exit statuses beyond 0 (success), 1 (failure) and 2 (bad usage or input); README's table.
enum ExitStatus : int {
  kExitRefused = 3,        ///< ident: the data cannot support a model worth writing (--force writes it)
  kExitUnstable = 4,       ///< tune robustness: the gains flew unstably at some corner
  kExitStopped = 10,       ///< fly: Ctrl-C or SIGTERM; landed
  kExitBox = 11,           ///< fly: the estimate left the box
  kExitEstimateLost = 12,  ///< fly: the estimate stayed lost
  kExitLinkLost = 13,      ///< fly: navdata silent
  kExitBattery = 14,       ///< fly: low battery
  kExitEmergency = 15,     ///< fly: the drone's emergency
  kExitTakeOff = 16,       ///< fly: no steady flight after take-off
  kExitLinkEnded = 17,     ///< fly: the emulator went away (lockstep)
  kExitNotLanded = 18,     ///< fly: the mission flew, but the landing was not confirmed
  kExitStalled = 19,       ///< fly: the control loop stalled until the keep-alive landed
};

/// The exit status of each way a flight ends: 0 for kCompleted, 10-17 else.
int exit_status(flight::EndCause c);

/// Runs the command line; returns the exit status: 0 success, 2 bad usage or bad input (one line
/// on stderr), 1 any other failure, and the statuses above.
int run(int argc, char** argv);

}  // namespace colibri::apps
