#pragma once
/// Cameras: perspective and orthographic, and framing that fits a box in view.

#include <optional>
#include <string>
#include <vector>

#include "turtle/plant.h"

namespace sylva::render {

using turtle::Vec3;

/// An axis-aligned box.
struct Bounds {
    Vec3 min{1e30f, 1e30f, 1e30f};   ///< lower corner (empty box: +huge)
    Vec3 max{-1e30f, -1e30f, -1e30f};  ///< upper corner (empty box: -huge)
    /// True when nothing was added.
    bool empty() const { return min.x > max.x; }
};

/// A pinhole or orthographic camera looking from `position` toward `target`.
struct Camera {
    enum class Projection { Perspective, Orthographic };
    Projection projection = Projection::Perspective;
    Vec3 position{0, 1, 5};  ///< eye, world space
    Vec3 target{0, 1, 0};    ///< a point on the view axis
    Vec3 up{0, 1, 0};        ///< roughly up; made orthogonal to the view axis
    float fovY = 35;         ///< perspective: vertical field of view, degrees
    float height = 2;        ///< orthographic: height of the view, world units
};

/// The named views of automatic framing.
enum class View {
    Front,         ///< looking along -Z
    Side,          ///< looking along -X
    Top,           ///< looking down -Y, +Z toward the bottom of the image
    ThreeQuarter,  ///< from the front-right and a little above (the default)
};

/// Parses a view name: `front`, `side`, `top`, `three-quarter`, each optionally prefixed
/// `ortho-` for the orthographic version. Empty when the name is unknown.
std::optional<std::pair<View, Camera::Projection>> parseView(const std::string& name);

/// The camera for `view` that fits `box` in an image of `aspect` = width / height, leaving
/// `margin` (a fraction of the view) free around it. Perspective cameras use `fovY`.
Camera frameView(View view, Camera::Projection projection, const Bounds& box, float aspect,
                 float margin = 0.08f, float fovY = 35);

/// The camera for `view` that fits every point of `points` (e.g. Scene::framingPoints()),
/// centred on their image: tighter than the bounding box when the plant does not fill it.
Camera frameView(View view, Camera::Projection projection, const std::vector<Vec3>& points,
                 float aspect, float margin = 0.08f, float fovY = 35);

}  // namespace sylva::render
