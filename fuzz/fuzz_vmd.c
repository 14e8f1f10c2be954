/* fuzz_vmd.c — libFuzzer entry for the VMD reader (see fuzz_targets.h). */
#include "fuzz_targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return fuzz_vmd(data, size); }
