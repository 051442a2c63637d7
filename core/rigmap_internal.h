/* Helpers shared by the rig-map sources (rigmap*.c); not part of the public API. */
#ifndef POISE_RIGMAP_INTERNAL_H
#define POISE_RIGMAP_INTERNAL_H

#include "poise/rigmap.h"

/* The name after the last ':' (drops a namespace such as "mixamorig:"). */
const char *rigmap_base_name(const char *name);
/* Case-insensitive comparison of a clip joint name (namespace dropped) with want. */
int rigmap_name_eq(const char *clip_name, const char *want);
/* 1 when joint s lies strictly below joint a in clip's hierarchy. */
int rigmap_is_below(const poise_clip *clip, int s, int a);
/* Canonical parent target of a target (-1 for the pelvis). */
int rigmap_target_parent(int target);
/* Nearest canonical ancestor of target that map has a source for, or -1. */
int rigmap_mapped_ancestor(const poise_rigmap *map, int target);
/* The point that ends the chain at joint j: its first End Site child of non-zero
 * length, else j itself. */
int rigmap_tip(const poise_clip *clip, int j);
/* 1 if target t is a left-side target; rigmap_mirror gives its right twin. */
int rigmap_is_left(int target);
int rigmap_mirror(int target);

#endif
