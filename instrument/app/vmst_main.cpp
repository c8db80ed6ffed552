#include "vmst/instrument/cli.h"

int main(int argc, char** argv) { return vmst::cli::run(argc, argv); }
