#pragma once
/// Internal to turtle/: the rotation matrix to quaternion conversion shared by the turtle's hot
/// loop (inline there) and turtle/skeleton.cpp. Not part of the public API.

#include <cmath>

namespace sylva::turtle::detail {

/// The quaternion (x, y, z, w; w >= 0) of the rotation whose matrix has the columns c0, c1, c2
/// (each an array of 3 doubles; orthonormal, determinant +1). Shepperd's method (J. Guidance
/// and Control 1(3), 1978): the largest of the four diagonal combinations is the square root
/// taken, so no division is by a small number. The result is as close to unit length as the
/// columns are to orthonormal (the turtle's frames: to double precision); callers with less
/// exact matrices normalise it.
inline void quatFromColumns(const double* c0, const double* c1, const double* c2, double* q) {
    // R(i, j) = row i of column j.
    const double r00 = c0[0], r10 = c0[1], r20 = c0[2];
    const double r01 = c1[0], r11 = c1[1], r21 = c1[2];
    const double r02 = c2[0], r12 = c2[1], r22 = c2[2];
    const double tr = r00 + r11 + r22;
    // r = 4 |c| for the component c chosen; the others are (sums or differences of off-diagonal
    // elements) / r: one square root and one division.
    if (tr > 0) {
        const double r = 2 * std::sqrt(tr + 1.0), k = 1 / r;
        q[3] = 0.25 * r;
        q[0] = (r21 - r12) * k;
        q[1] = (r02 - r20) * k;
        q[2] = (r10 - r01) * k;
    } else if (r00 > r11 && r00 > r22) {
        const double r = 2 * std::sqrt(1.0 + r00 - r11 - r22), k = 1 / r;
        q[3] = (r21 - r12) * k;
        q[0] = 0.25 * r;
        q[1] = (r01 + r10) * k;
        q[2] = (r02 + r20) * k;
    } else if (r11 > r22) {
        const double r = 2 * std::sqrt(1.0 + r11 - r00 - r22), k = 1 / r;
        q[3] = (r02 - r20) * k;
        q[0] = (r01 + r10) * k;
        q[1] = 0.25 * r;
        q[2] = (r12 + r21) * k;
    } else {
        const double r = 2 * std::sqrt(1.0 + r22 - r00 - r11), k = 1 / r;
        q[3] = (r10 - r01) * k;
        q[0] = (r02 + r20) * k;
        q[1] = (r12 + r21) * k;
        q[2] = 0.25 * r;
    }
    // One sign for each rotation (q and -q are the same one); w > 0 already when tr > 0.
    if (q[3] < 0)
        for (int i = 0; i < 4; ++i) q[i] = -q[i];
}

}  // namespace sylva::turtle::detail
