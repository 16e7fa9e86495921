#include "server/run.h"

int main(int argc, char** argv) {
  return sv::cli::Run(argc, argv);
}
