// colibri: one executable, subcommands in colibri::apps.
#include "colibri/apps/cli.hpp"

int main(int argc, char** argv) { return colibri::apps::run(argc, argv); }
