// Named views and automatic framing.

#include "render/camera.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "render/sampling.h"

namespace sylva::render {

namespace {

using namespace math;  // NOLINT: vector algebra

}  // namespace

std::optional<std::pair<View, Camera::Projection>> parseView(const std::string& name) {
    std::string n = name;
    Camera::Projection projection = Camera::Projection::Perspective;
    if (n.rfind("ortho-", 0) == 0) {
        projection = Camera::Projection::Orthographic;
        n = n.substr(6);
    }
    if (n == "front") return std::pair{View::Front, projection};
    if (n == "side") return std::pair{View::Side, projection};
    if (n == "top") return std::pair{View::Top, projection};
    if (n == "three-quarter") return std::pair{View::ThreeQuarter, projection};
    return std::nullopt;
}

Camera frameView(View view, Camera::Projection projection, const Bounds& box, float aspect,
                 float margin, float fovY) {
    Bounds b = box;
    if (b.empty()) b = Bounds{{-1, 0, -1}, {1, 2, 1}};
    std::vector<Vec3> corners(8);
    for (int i = 0; i < 8; ++i)
        corners[i] = Vec3{(i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y,
                          (i & 4) ? b.max.z : b.min.z};
    return frameView(view, projection, corners, aspect, margin, fovY);
}

Camera frameView(View view, Camera::Projection projection, const std::vector<Vec3>& points,
                 float aspect, float margin, float fovY) {
    if (points.empty()) return frameView(view, projection, Bounds{}, aspect, margin, fovY);
    // toward: from the plant toward the eye.
    Vec3 toward{0, 0, 1}, up{0, 1, 0};
    switch (view) {
        case View::Front: break;
        case View::Side: toward = {1, 0, 0}; break;
        case View::Top:
            toward = {0, 1, 0};
            up = {0, 0, -1};  // +Z toward the bottom of the image
            break;
        case View::ThreeQuarter:
            // From the front-right, about 35 degrees around and 10 degrees above: low enough
            // that the sky shows above the plant, as in a photograph taken standing.
            toward = normalize(Vec3{0.55f, 0.17f, 0.80f});
            break;
    }
    const Vec3 w = toward;
    const Vec3 u = normalize(cross(up, w));
    const Vec3 v = cross(w, u);
    Vec3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
    for (const Vec3& p : points) {
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    Vec3 center = (lo + hi) * 0.5f;
    const float fill = std::clamp(1.0f - 2.0f * margin, 0.05f, 1.0f);

    Camera cam;
    cam.projection = projection;
    cam.up = v;
    cam.fovY = fovY;
    if (projection == Camera::Projection::Orthographic) {
        float x0 = 1e30f, x1 = -1e30f, y0 = 1e30f, y1 = -1e30f, z1 = -1e30f;
        for (const Vec3& p : points) {
            const Vec3 c = p - center;
            x0 = std::min(x0, dot(c, u)), x1 = std::max(x1, dot(c, u));
            y0 = std::min(y0, dot(c, v)), y1 = std::max(y1, dot(c, v));
            z1 = std::max(z1, dot(c, w));
        }
        const Vec3 mid = center + u * (0.5f * (x0 + x1)) + v * (0.5f * (y0 + y1));
        cam.height = std::max({(y1 - y0), (x1 - x0) / aspect, 1e-6f}) / fill;
        cam.target = mid;
        cam.position = mid + w * (z1 + cam.height);  // in front of everything
        return cam;
    }
    // Perspective: the smallest distance along w at which every point is inside the frustum
    // shrunk by the margin: |x| <= (D - z) tan(fovX/2) and |y| <= (D - z) tan(fovY/2). Then
    // the view is shifted to centre the points' image, and the distance found again.
    const float tanY = std::tan(fovY * kPi / 360.0f) * fill;
    const float tanX = tanY * aspect;
    auto fitDistance = [&](Vec3 c0) {
        float distance = 0;
        for (const Vec3& p : points) {
            const Vec3 c = p - c0;
            const float x = dot(c, u), y = dot(c, v), z = dot(c, w);
            distance = std::max({distance, z + std::abs(x) / tanX, z + std::abs(y) / tanY});
        }
        return distance;
    };
    float distance = fitDistance(center);
    float sx0 = 1e30f, sx1 = -1e30f, sy0 = 1e30f, sy1 = -1e30f;
    for (const Vec3& p : points) {
        const Vec3 c = p - center;
        const float depth = std::max(distance - dot(c, w), 1e-6f);
        const float sx = dot(c, u) / depth, sy = dot(c, v) / depth;
        sx0 = std::min(sx0, sx), sx1 = std::max(sx1, sx);
        sy0 = std::min(sy0, sy), sy1 = std::max(sy1, sy);
    }
    center = center + u * (0.5f * (sx0 + sx1) * distance) + v * (0.5f * (sy0 + sy1) * distance);
    distance = fitDistance(center);
    cam.target = center;
    cam.position = center + w * distance;
    return cam;
}

}  // namespace sylva::render
