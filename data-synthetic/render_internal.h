/* Internal to the renderer: capsule meshes. Not a public API. */
#ifndef POISE_RENDER_INTERNAL_H
#define POISE_RENDER_INTERNAL_H

#include "render.h"

/* A closed triangle mesh of one capsule in its joint's frame, wound counter-clockwise
 * about the outward normals. */
typedef struct capsule_mesh {
    int joint;
    int nverts, ntris;
    poise_vec3 *pos, *normal; /* nverts each, joint frame */
    int (*tri)[3];            /* ntris */
} capsule_mesh;

/* Builds the mesh of c with `sides` segments around the axis and sides/4 rings per
 * hemisphere. 0 on success, -1 out of memory. */
int capsule_mesh_build(const poise_capsule *c, int sides, capsule_mesh *m);
void capsule_mesh_free(capsule_mesh *m);

#endif
