/* fuzz_tflite.c — libFuzzer entry for the tflite reader (see fuzz_targets.h). */
#include "fuzz_targets.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return fuzz_tflite(data, size); }
