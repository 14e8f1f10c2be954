/* fuzz_pmx.c — libFuzzer entry for the PMX/PMD reader (see fuzz_targets.h). */
#include "fuzz_targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return fuzz_pmx(data, size); }
