// triangulatePolygon (CGAL constrained Delaunay on the best-fit plane) and checkTriangleMesh.

#include "turtle/triangulate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace sylva::turtle {
namespace {

struct P2 {
    double x, y;
};

double shoelace(const std::vector<P2>& p) {
    double a = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        const P2& u = p[i];
        const P2& v = p[(i + 1) % p.size()];
        a += u.x * v.y - v.x * u.y;
    }
    return 0.5 * a;
}

double cross2(const P2& o, const P2& a, const P2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool insidePolygon(const std::vector<P2>& poly, P2 q) {  // even-odd rule
    bool in = false;
    for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
        if ((poly[i].y > q.y) != (poly[j].y > q.y) &&
            q.x < (poly[j].x - poly[i].x) * (q.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
            in = !in;
    }
    return in;
}

std::vector<Vec3> inPlaneZ0(const std::vector<P2>& p) {
    std::vector<Vec3> out;
    for (const P2& q : p) out.push_back(Vec3{float(q.x), float(q.y), 0});
    return out;
}

// Checks a triangulation of a counter-clockwise 2D polygon: n-2 triangles, each
// counter-clockwise, each inside the polygon (centroid and edge midpoints), areas summing to
// the polygon's within 1e-6 relative.
void expectValidTriangulation(const std::vector<P2>& poly, const std::vector<uint32_t>& tris) {
    ASSERT_EQ(tris.size(), 3 * (poly.size() - 2));
    double sum = 0;
    for (size_t t = 0; t < tris.size(); t += 3) {
        ASSERT_LT(tris[t], poly.size());
        ASSERT_LT(tris[t + 1], poly.size());
        ASSERT_LT(tris[t + 2], poly.size());
        const P2 a = poly[tris[t]], b = poly[tris[t + 1]], c = poly[tris[t + 2]];
        const double area = 0.5 * cross2(a, b, c);
        EXPECT_GT(area, 0) << "triangle " << t / 3 << " is clockwise or degenerate";
        sum += area;
        const P2 centroid{(a.x + b.x + c.x) / 3, (a.y + b.y + c.y) / 3};
        EXPECT_TRUE(insidePolygon(poly, centroid)) << "triangle " << t / 3 << " outside";
        // Points just inside each edge, to catch triangles bridging across a notch.
        for (auto [u, v, w] : {std::array{a, b, c}, std::array{b, c, a}, std::array{c, a, b}}) {
            const P2 q{0.98 * (u.x + v.x) / 2 + 0.02 * w.x, 0.98 * (u.y + v.y) / 2 + 0.02 * w.y};
            EXPECT_TRUE(insidePolygon(poly, q)) << "triangle " << t / 3 << " crosses outside";
        }
    }
    const double expected = shoelace(poly);
    EXPECT_NEAR(sum, expected, 1e-6 * std::abs(expected));
}

TEST(TriangulatePolygon, SquareIsTwoTrianglesOfUnitArea) {
    const std::vector<P2> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    expectValidTriangulation(square, triangulatePolygon(inPlaneZ0(square)));
}

TEST(TriangulatePolygon, ConcaveLShapeAreaThree) {
    // A 2x2 square without its upper-right unit square: area 3, one reflex vertex at (1,1).
    const std::vector<P2> l{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
    const auto tris = triangulatePolygon(inPlaneZ0(l));
    EXPECT_DOUBLE_EQ(shoelace(l), 3.0);
    expectValidTriangulation(l, tris);
}

std::vector<P2> star(int points, double outer, double inner) {
    std::vector<P2> p;
    for (int i = 0; i < 2 * points; ++i) {
        const double a = M_PI * i / points;
        const double r = i % 2 ? inner : outer;
        p.push_back({r * std::cos(a), r * std::sin(a)});
    }
    return p;
}

TEST(TriangulatePolygon, FivePointedStar) {
    const auto s = star(5, 1.0, 0.38);
    expectValidTriangulation(s, triangulatePolygon(inPlaneZ0(s)));
}

TEST(TriangulatePolygon, CombWithManyReflexVertices) {
    // Teeth of width 0.5 and height 2 on a base 1 tall: 8 teeth.
    std::vector<P2> comb{{0, 0}, {8, 0}};
    for (int i = 7; i >= 0; --i) {
        comb.push_back({i + 1.0, 3});
        comb.push_back({i + 0.5, 3});
        comb.push_back({i + 0.5, 1});
        comb.push_back({double(i), 1});
    }
    EXPECT_NEAR(shoelace(comb), 8 * 1 + 8 * 0.5 * 2, 1e-12);
    expectValidTriangulation(comb, triangulatePolygon(inPlaneZ0(comb)));
}

TEST(TriangulatePolygon, RandomStarShapedPolygonFixedSeed) {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<double> radius(0.2, 1.0);
    std::vector<P2> p;
    for (int i = 0; i < 40; ++i) {
        const double a = 2 * M_PI * i / 40, r = radius(rng);
        p.push_back({r * std::cos(a), r * std::sin(a)});
    }
    expectValidTriangulation(p, triangulatePolygon(inPlaneZ0(p)));
}

TEST(TriangulatePolygon, StarInATiltedPlaneKeepsAreaAndWinding) {
    // The star rotated about (1,1,1)/sqrt3 by 50 degrees and moved: the projection onto the
    // best-fit plane must recover the same triangles' area, and their normals the polygon's.
    const auto s = star(6, 2.0, 0.9);
    const double c = std::cos(0.87), sn = std::sin(0.87), k = 1 / std::sqrt(3.0);
    // Rodrigues' rotation about the unit axis (k, k, k).
    auto rotate = [&](double x, double y, double z, double out[3]) {
        const double dot = k * (x + y + z);
        const double ax[3] = {k * (z - y), k * (x - z), k * (y - x)};  // axis x v
        const double v[3] = {x, y, z};
        for (int i = 0; i < 3; ++i) out[i] = v[i] * c + ax[i] * sn + k * dot * (1 - c);
    };
    std::vector<Vec3> poly;
    for (const P2& q : s) {
        double r[3];
        rotate(q.x, q.y, 0, r);
        poly.push_back(Vec3{float(r[0] + 3), float(r[1] - 1), float(r[2] + 0.5)});
    }
    const auto tris = triangulatePolygon(poly);
    ASSERT_EQ(tris.size(), 3 * (poly.size() - 2));
    double normal[3];
    rotate(0, 0, 1, normal);  // the rotated +Z
    const double nx = normal[0], ny = normal[1], nz = normal[2];
    double sum = 0;
    for (size_t t = 0; t < tris.size(); t += 3) {
        const Vec3 a = poly[tris[t]], b = poly[tris[t + 1]], d = poly[tris[t + 2]];
        const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
        const double vx = d.x - a.x, vy = d.y - a.y, vz = d.z - a.z;
        const double wx = uy * vz - uz * vy, wy = uz * vx - ux * vz, wz = ux * vy - uy * vx;
        const double signedArea = 0.5 * (wx * nx + wy * ny + wz * nz);
        EXPECT_GT(signedArea, 0);
        sum += signedArea;
    }
    // Float input: 1e-6 relative is about the rounding of the rotated coordinates.
    EXPECT_NEAR(sum, shoelace(s), 1e-6 * shoelace(s) + 2e-6);
}

TEST(TriangulatePolygon, ClockwisePolygonGivesClockwiseTriangles) {
    std::vector<P2> l{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
    std::reverse(l.begin(), l.end());
    const auto tris = triangulatePolygon(inPlaneZ0(l));
    ASSERT_EQ(tris.size(), 12u);
    double sum = 0;
    for (size_t t = 0; t < tris.size(); t += 3) {
        const double a = 0.5 * cross2(l[tris[t]], l[tris[t + 1]], l[tris[t + 2]]);
        EXPECT_LT(a, 0);
        sum += a;
    }
    EXPECT_NEAR(sum, -3.0, 3e-6);
}

TEST(TriangulatePolygon, DegenerateInputsGiveNothing) {
    EXPECT_TRUE(triangulatePolygon({}).empty());
    EXPECT_TRUE(triangulatePolygon({{0, 0, 0}, {1, 0, 0}}).empty());
    EXPECT_TRUE(triangulatePolygon({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}).empty());
}

TEST(TriangulatePolygon, RepeatedVertexIsMerged) {
    // A square whose first corner is repeated (as `.` twice would give).
    const std::vector<Vec3> sq{{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    const auto tris = triangulatePolygon(sq);
    ASSERT_EQ(tris.size(), 6u);
    for (uint32_t i : tris) EXPECT_NE(i, 1u);
}

TEST(TriangulatePolygon, SelfIntersectingPentagramFallsBackToAFan) {
    // {5/2}: every second vertex of a pentagon, so the edges cross (a bow-tie would have a
    // zero Newell normal and count as degenerate).
    std::vector<Vec3> pentagram;
    for (int i = 0; i < 5; ++i) {
        const double a = 2 * M_PI * (2 * i) / 5;
        pentagram.push_back(Vec3{float(std::cos(a)), float(std::sin(a)), 0});
    }
    EXPECT_EQ(triangulatePolygon(pentagram), (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
    const std::vector<Vec3> bowTie{{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
    EXPECT_TRUE(triangulatePolygon(bowTie).empty());
}

TEST(CheckTriangleMesh, TetrahedronVolumeOneSixth) {
    const std::vector<Vec3> p{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<uint32_t> t{0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    const MeshCheck c = checkTriangleMesh(p, t);
    EXPECT_TRUE(c.valid);
    EXPECT_TRUE(c.closed);
    EXPECT_TRUE(c.outward);
    EXPECT_EQ(c.components, 1);
    EXPECT_NEAR(c.volume, 1.0 / 6.0, 1e-12);
    EXPECT_NEAR(c.area, 1.5 + std::sqrt(3.0) / 2, 1e-7);

    const MeshCheck open = checkTriangleMesh(p, {t.begin(), t.end() - 3});
    EXPECT_TRUE(open.valid);
    EXPECT_FALSE(open.closed);

    std::vector<uint32_t> inward = t;
    for (size_t i = 0; i < inward.size(); i += 3) std::swap(inward[i + 1], inward[i + 2]);
    const MeshCheck in = checkTriangleMesh(p, inward);
    EXPECT_TRUE(in.closed);
    EXPECT_FALSE(in.outward);
    EXPECT_NEAR(in.volume, -1.0 / 6.0, 1e-12);
}

TEST(CheckTriangleMesh, MisorientedFaceIsInvalid) {
    const std::vector<Vec3> p{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    // The second triangle uses the edge 1->2 in the same direction as the first.
    EXPECT_FALSE(checkTriangleMesh(p, {0, 1, 2, 1, 2, 3}).valid);
    EXPECT_TRUE(checkTriangleMesh(p, {0, 1, 2, 2, 1, 3}).valid);
}

}  // namespace
}  // namespace sylva::turtle
