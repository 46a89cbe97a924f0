#pragma once
/// Internal to turtle/: the rotation matrix to quaternion conversion shared by the turtle's hot
/// loop (inline there) and turtle/skeleton.cpp. Not part of the public API.

#include <cmath>

namespace sylva::turtle::detail {

/// The unit quaternion (x, y, z, w; w >= 0) of the rotation whose matrix has the columns
/// c0, c1, c2 (each an array of 3 doubles; orthonormal, determinant +1). Shepperd's method
/// (J. Guidance and Control 1(3), 1978): the largest of the four diagonal combinations is
/// the square root taken, so no division is by a small number.
inline void quatFromColumns(const double* c0, const double* c1, const double* c2, double* q) {
    // R(i, j) = row i of column j.
    const double r00 = c0[0], r10 = c0[1], r20 = c0[2];
    const double r01 = c1[0], r11 = c1[1], r21 = c1[2];
    const double r02 = c2[0], r12 = c2[1], r22 = c2[2];
    const double tr = r00 + r11 + r22;
    if (tr > 0) {
        const double k = 0.5 / std::sqrt(tr + 1.0);
        q[3] = 0.25 / k;
        q[0] = (r21 - r12) * k;
        q[1] = (r02 - r20) * k;
        q[2] = (r10 - r01) * k;
    } else if (r00 > r11 && r00 > r22) {
        const double k = 0.5 / std::sqrt(1.0 + r00 - r11 - r22);
        q[3] = (r21 - r12) * k;
        q[0] = 0.25 / k;
        q[1] = (r01 + r10) * k;
        q[2] = (r02 + r20) * k;
    } else if (r11 > r22) {
        const double k = 0.5 / std::sqrt(1.0 + r11 - r00 - r22);
        q[3] = (r02 - r20) * k;
        q[0] = (r01 + r10) * k;
        q[1] = 0.25 / k;
        q[2] = (r12 + r21) * k;
    } else {
        const double k = 0.5 / std::sqrt(1.0 + r22 - r00 - r11);
        q[3] = (r10 - r01) * k;
        q[0] = (r02 + r20) * k;
        q[1] = (r12 + r21) * k;
        q[2] = 0.25 / k;
    }
    // One sign for each rotation (q and -q are the same one), and unit length against the
    // round-off of a frame that is orthonormal only to double precision.
    const double s = (q[3] < 0 ? -1.0 : 1.0) /
                     std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; ++i) q[i] *= s;
}

}  // namespace sylva::turtle::detail
