/* Plane-to-plane homography from four point pairs. */
#ifndef POISE_HOMOGRAPHY_H
#define POISE_HOMOGRAPHY_H

/* The homography h (3 x 3, row-major, h[8] = 1) taking src[k] to dst[k] for
 * k = 0..3: dst ~ h (src, 1). Direct linear transform, the 8 x 8 system solved by
 * Gaussian elimination with partial pivoting. Returns -1 (h undefined) when the
 * points are degenerate (a pivot below 1e-14: three of them on a line), else 0. */
int poise_homography_4pt(const double src[4][2], const double dst[4][2], double h[9]);

#endif
