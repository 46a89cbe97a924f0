#pragma once
/// Plant: what the turtle builds from an interpreted string — a bone hierarchy, the organs on
/// it and the materials — and SkinnedMesh, the skin bound to the bones. Plain structs of flat
/// arrays of our own types: no GLM, CGAL or OpenSubdiv type appears here.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sylva::turtle {

/// A 3-vector of floats (positions, directions). World convention: Y up, as glTF.
struct Vec3 {
    float x = 0, y = 0, z = 0;
};

/// An affine transform as a column-major 4x4 matrix (glTF's layout): m[12..14] is the
/// translation, columns 0..2 are the images of the X, Y and Z axes.
struct Transform {
    std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

/// A rotation as a unit quaternion, in glTF's component order (x, y, z, w).
struct Quat {
    float x = 0, y = 0, z = 0, w = 1;
};

/// A rigid transform in 28 bytes: p -> rotation(p) + translation. Turtle frames are rigid
/// (the turtle's scale changes step lengths, not frames); turtle/skeleton.h has the operations
/// and the conversion to a matrix.
struct Rigid {
    Quat rotation;
    Vec3 translation;
};

/// The bone hierarchy. One entry per drawn segment (`F`, `G`), in creation order, so a parent
/// always precedes its children and one forward pass composes world transforms.
///
/// A bone's local frame: origin at the segment's base, +Y along the segment (the turtle's
/// heading H), +Z the turtle's up U, +X = Y x Z (= -L, since H x L = U). `restWorld` maps
/// bone space to world space at rest. It is the one rest transform stored: it is what the
/// turtle computes exactly, and 56 bytes a bone in all keep a million-bone plant cheap to
/// build. The transform relative to the parent and the inverse bind matrices are derived
/// from it, a bone at a time and independently of depth (turtle/skeleton.h: restLocal,
/// restLocalTransforms, inverseBindMatrices).
struct Skeleton {
    std::vector<int32_t> parent;       ///< index of the parent bone, -1 for a root
    std::vector<Rigid> restWorld;      ///< rest transform, bone space to world space
    std::vector<float> length;         ///< segment length (world units, scale applied)
    std::vector<float> radiusBase;     ///< tube radius at the base (half the line width)
    std::vector<float> radiusTip;      ///< tube radius at the tip
    std::vector<uint16_t> order;       ///< branching order: 0 on the main axis, +1 per `[`
    std::vector<uint32_t> depth;       ///< bones between this one and its root
    std::vector<uint16_t> material;    ///< color / material index when it was drawn
    std::vector<uint32_t> module;      ///< index in the interpreted string of the F/G that drew it

    /// Number of bones.
    size_t size() const { return parent.size(); }
};

/// Kinds of organ the turtle attaches to bones.
enum class OrganKind : uint8_t {
    Polygon,  ///< `{ ... }` with `.`/`f`/`F` vertices: a flat (possibly concave) polygon
    Surface,  ///< `~name`: a predefined surface at the turtle frame
    Sphere,   ///< `@O(d)`
    Disc,     ///< `@c(d)`: a disc in the turtle's HL plane
};

/// Organs: everything drawn that is not a tube. Each is attached to the bone current when it
/// was drawn (-1 when no bone had been drawn yet) and follows that bone rigidly.
struct Organs {
    std::vector<OrganKind> kind;
    std::vector<int32_t> bone;         ///< the bone it follows, or -1
    std::vector<Rigid> frame;          ///< turtle frame where it was drawn (world space),
                                       ///< same axes as a bone's local frame
    std::vector<Vec3> scale;           ///< size: diameter for spheres and discs, the ~ module's
                                       ///< parameters for surfaces, (1,1,1) for polygons
    std::vector<uint16_t> material;    ///< color / material index
    std::vector<uint32_t> module;      ///< index in the interpreted string
    std::vector<uint32_t> surface;     ///< for Surface: index into Plant::surfaceNames
    std::vector<uint32_t> vertexStart; ///< for Polygon: size()+1 offsets into polygonVertices
    std::vector<Vec3> polygonVertices; ///< polygon vertices in world space, polygon after polygon

    /// Number of organs.
    size_t size() const { return kind.size(); }
};

/// A built plant, before skinning.
struct Plant {
    Skeleton skeleton;
    Organs organs;
    std::vector<std::string> surfaceNames;  ///< names used by `~` modules (without the `~`)
    Vec3 boundsMin, boundsMax;              ///< world-space bounds of everything drawn
};

/// The subdivision cage of the tubes: a polygon mesh (quads around the tubes, the caps as
/// polygons or fans) with skin influences, refined by OpenSubdiv into a SkinnedMesh.
struct Cage {
    std::vector<Vec3> positions;                  ///< rest pose, world space
    std::vector<std::array<float, 2>> uvs;        ///< u around (0..1), v along (length units)
    std::vector<std::array<uint16_t, 4>> joints;  ///< at most four influences a vertex
    std::vector<std::array<float, 4>> weights;    ///< summing to 1
    std::vector<uint32_t> faceSize;               ///< vertices of each face (4 on the sides)
    std::vector<uint32_t> faceIndices;            ///< the faces' vertices, face after face
    std::vector<uint16_t> faceMaterial;           ///< material index of each face

    /// Number of vertices.
    size_t vertexCount() const { return positions.size(); }
    /// Number of faces.
    size_t faceCount() const { return faceSize.size(); }
};

/// The skin: a triangle mesh bound to the skeleton with at most four influences per
/// vertex, the weights of each vertex summing to 1.
struct SkinnedMesh {
    std::vector<Vec3> positions;                  ///< rest pose, world space
    std::vector<Vec3> normals;                    ///< unit normals
    std::vector<std::array<float, 2>> uvs;        ///< tubes: u around (0..1), v along (length)
    std::vector<std::array<uint16_t, 4>> joints;  ///< bone indices (unused slots: 0)
    std::vector<std::array<float, 4>> weights;    ///< matching weights (unused slots: 0)
    std::vector<uint32_t> indices;                ///< triangles, 3 indices each
    std::vector<uint16_t> triangleMaterial;       ///< material index of each triangle

    /// Number of vertices.
    size_t vertexCount() const { return positions.size(); }
    /// Number of triangles.
    size_t triangleCount() const { return indices.size() / 3; }
};

}  // namespace sylva::turtle
