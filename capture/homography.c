#include "poise/homography.h"

#include <math.h>
#include <string.h>

int poise_homography_4pt(const double src[4][2], const double dst[4][2], double h[9]) {
    double A[8][9];
    for (int k = 0; k < 4; k++) {
        double x = src[k][0], y = src[k][1], u = dst[k][0], v = dst[k][1];
        double r0[9] = {x, y, 1, 0, 0, 0, -u * x, -u * y, u};
        double r1[9] = {0, 0, 0, x, y, 1, -v * x, -v * y, v};
        memcpy(A[2 * k], r0, sizeof r0), memcpy(A[2 * k + 1], r1, sizeof r1);
    }
    for (int i = 0; i < 8; i++) {
        int p = i;
        for (int r = i + 1; r < 8; r++)
            if (fabs(A[r][i]) > fabs(A[p][i])) p = r;
        if (fabs(A[p][i]) < 1e-14) return -1;
        if (p != i)
            for (int k = 0; k < 9; k++) {
                double t = A[i][k];
                A[i][k] = A[p][k], A[p][k] = t;
            }
        for (int r = 0; r < 8; r++) {
            if (r == i) continue;
            double f = A[r][i] / A[i][i];
            for (int k = i; k < 9; k++)
                A[r][k] -= f * A[i][k];
        }
    }
    for (int i = 0; i < 8; i++)
        h[i] = A[i][8] / A[i][i];
    h[8] = 1;
    return 0;
}
