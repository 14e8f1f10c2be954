/*
 * blocks_internal.h — what segment.c and beats.c share.
 */
#ifndef KIRE_BLOCKS_INTERNAL_H
#define KIRE_BLOCKS_INTERNAL_H

#include "kire/blocks.h"

/* b's blocks (block_first, block_last, n_blocks) again from its control
 * points' boundary flags: each block from one boundary to the next. */
kire_status kire_blocks_index(kire_blocks *b, kire_error *err);

#endif
