// The `colibri` command line: subcommands over the libraries (docs/cli.md).
#pragma once

namespace colibri::apps {

/// Runs the command line; returns the exit status: 0 success, 2 bad usage or bad input (one line
/// on stderr), 1 any other failure.
int run(int argc, char** argv);

}  // namespace colibri::apps
