// Turtle interpretation (ABOP section 1.5, 2.2; cpfg manual section 6): geometry against hand
// computation, the skeleton's parent/order/depth arrays, organ attachment, radii, cut, the
// query hook and errors.
//
// Strings are given as grammar axioms and interpreted as they stand (Grammar::axiom), so that
// `%` reaches the turtle; grammars are derived only where the test is about derivation.
// Positions are floats in the Plant: tolerances are 1e-5 for unit-sized figures unless stated.

#include "turtle/turtle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/grammar.h"
#include "lsystem/lstring.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"
#include "turtle/plant.h"
#include "turtle/skeleton.h"

namespace sylva::turtle {
namespace {

using lsys::Grammar;
using lsys::LString;

constexpr double kTol = 1e-5;

Grammar parseOk(const std::string& text) {
    lsys::Result<Grammar> g = lsys::parseGrammarString(text);
    if (!g.ok()) {
        std::string msg;
        for (const auto& d : g.diagnostics) msg += lsys::formatDiagnostic(d) + "\n";
        ADD_FAILURE() << "parse failed for:\n" << text << "\n" << msg;
        return lsys::parseGrammarString("axiom: X\n").value.value();
    }
    return std::move(*g.value);
}

// The grammar whose axiom is `axiom`, with optional extra statements before it.
Grammar axiomGrammar(const std::string& axiom, const std::string& extra = "") {
    return parseOk("lsystem: 1\n" + extra + "axiom: " + axiom + "\nendlsystem\n");
}

Plant interpretOk(const LString& s, const Grammar& g, const InterpretOptions& o = {}) {
    lsys::Result<Plant> p = interpret(s, g, o);
    if (!p.ok()) {
        ADD_FAILURE() << "interpret failed: "
                      << (p.diagnostics.empty() ? "" : p.diagnostics[0].message);
        return Plant{};
    }
    return std::move(*p.value);
}

// Interprets the axiom `axiom` (angle increment and other statements in `extra`).
Plant plantOf(const std::string& axiom, const std::string& extra = "",
              const InterpretOptions& o = {}) {
    Grammar g = axiomGrammar(axiom, extra);
    return interpretOk(g.axiom, g, o);
}

struct D3 {
    double x, y, z;
};
D3 column(const Transform& t, int c) { return {t.m[c * 4], t.m[c * 4 + 1], t.m[c * 4 + 2]}; }
D3 column(const Rigid& r, int c) { return column(toMatrix(r), c); }
D3 basePos(const Plant& p, size_t b) { return column(p.skeleton.restWorld[b], 3); }
D3 heading(const Plant& p, size_t b) { return column(p.skeleton.restWorld[b], 1); }
D3 tipPos(const Plant& p, size_t b) {
    D3 o = basePos(p, b), h = heading(p, b);
    double l = p.skeleton.length[b];
    return {o.x + h.x * l, o.y + h.y * l, o.z + h.z * l};
}

#define EXPECT_VEC_NEAR(v, ex, ey, ez, tol) \
    do {                                    \
        D3 v_ = (v);                        \
        EXPECT_NEAR(v_.x, (ex), (tol));     \
        EXPECT_NEAR(v_.y, (ey), (tol));     \
        EXPECT_NEAR(v_.z, (ez), (tol));     \
    } while (0)

// ---- Geometry ------------------------------------------------------------------------------

TEST(TurtleGeometry, FPlusFAt90EndsAtMinus1_1_0) {
    // H = +Y: F reaches (0,1,0); + turns H toward L = -X; F reaches (-1,1,0).
    Plant p = plantOf("F+F", "angle increment: 90\n");
    ASSERT_EQ(p.skeleton.size(), 2u);
    EXPECT_VEC_NEAR(basePos(p, 1), 0, 1, 0, kTol);
    EXPECT_VEC_NEAR(tipPos(p, 1), -1, 1, 0, kTol);
    EXPECT_VEC_NEAR(heading(p, 1), -1, 0, 0, kTol);
}

TEST(TurtleGeometry, MinusTurnsClockwiseAndDefaultAngleIs45) {
    Plant p = plantOf("-F");
    ASSERT_EQ(p.skeleton.size(), 1u);
    double s = std::sqrt(0.5);
    EXPECT_VEC_NEAR(tipPos(p, 0), s, s, 0, kTol);
}

TEST(TurtleGeometry, PitchAndRollFollowTheFrame) {
    // &(90): H turns toward -U, so F goes to (0,0,-1); U becomes the old H (+Y).
    Plant p = plantOf("&(90)F");
    EXPECT_VEC_NEAR(tipPos(p, 0), 0, 0, -1, kTol);
    EXPECT_VEC_NEAR(column(p.skeleton.restWorld[0], 2), 0, 1, 0, kTol);
    // ^(90): toward +U.
    p = plantOf("^(90)F");
    EXPECT_VEC_NEAR(tipPos(p, 0), 0, 0, 1, kTol);
    // \(90) then +(90): rolling left turns L toward -U, so L = -Z and + goes to -Z.
    p = plantOf("\\(90)+(90)F");
    EXPECT_VEC_NEAR(tipPos(p, 0), 0, 0, -1, kTol);
    // /(90) then +(90): L = +Z.
    p = plantOf("/(90)+(90)F");
    EXPECT_VEC_NEAR(tipPos(p, 0), 0, 0, 1, kTol);
    // | turns 180 degrees about U.
    p = plantOf("|F");
    EXPECT_VEC_NEAR(tipPos(p, 0), 0, -1, 0, kTol);
}

TEST(TurtleGeometry, FrameStaysRightHandedHxLisU) {
    Plant p = plantOf("&(31)/(47)+(13)\\(71)^(5)F");
    const Transform t = toMatrix(p.skeleton.restWorld[0]);
    D3 x = column(t, 0), y = column(t, 1), z = column(t, 2);
    // +X = -L and H x L = U means Y x Z = X.
    D3 yz{y.y * z.z - y.z * z.y, y.z * z.x - y.x * z.z, y.x * z.y - y.y * z.x};
    EXPECT_VEC_NEAR(yz, x.x, x.y, x.z, kTol);
    EXPECT_NEAR(x.x * x.x + x.y * x.y + x.z * x.z, 1, kTol);
    EXPECT_NEAR(x.x * y.x + x.y * y.y + x.z * y.z, 0, kTol);
}

TEST(TurtleGeometry, QuadraticKochIslandClosesOnItself) {
    // The quadratic Koch island of ABOP section 1.3 (Fig 1.7; 18 segments a side, n = 2):
    // every vertex lies on the unit lattice and the curve ends where it started.
    Grammar g = parseOk(
        "lsystem: 1\nangle increment: 90\naxiom: F-F-F-F\n"
        "F --> F+FF-FF-F-F+F+FF-F-F+F+FF+FF-F\nendlsystem\n");
    lsys::DeriveOptions d;
    d.steps = 2;
    lsys::Result<LString> s = lsys::derive(g, d);
    ASSERT_TRUE(s.ok());
    Plant p = interpretOk(*s.value, g);
    ASSERT_EQ(p.skeleton.size(), 4u * 18 * 18);
    for (size_t b = 0; b < p.skeleton.size(); ++b) {
        D3 o = basePos(p, b);
        ASSERT_NEAR(o.x, std::round(o.x), 1e-4) << "bone " << b;
        ASSERT_NEAR(o.y, std::round(o.y), 1e-4) << "bone " << b;
    }
    EXPECT_VEC_NEAR(tipPos(p, p.skeleton.size() - 1), 0, 0, 0, 1e-4);
    // One root, a single chain.
    for (size_t b = 1; b < p.skeleton.size(); ++b) ASSERT_EQ(p.skeleton.parent[b], int(b - 1));
}

TEST(TurtleGeometry, KochCurvesOfFig1_9aClose) {
    // ABOP Fig 1.9a from the examples (n = 4): each side's replacement turns by -360 degrees
    // in all, so the four sides are the same path rotated by 0, 90, 180, 270 degrees: closed.
    lsys::Result<Grammar> g = lsys::parseGrammarFile(SYLVA_EXAMPLES_DIR "/abop/fig1_9a.lsys");
    ASSERT_TRUE(g.ok());
    lsys::Result<LString> s = lsys::derive(*g.value);
    ASSERT_TRUE(s.ok());
    Plant p = interpretOk(*s.value, *g.value);
    ASSERT_EQ(p.skeleton.size(), 4u * 8 * 8 * 8 * 8);
    EXPECT_VEC_NEAR(tipPos(p, p.skeleton.size() - 1), 0, 0, 0, 1e-3);
}

TEST(TurtleGeometry, Fig1_24aAtN1BranchEndPoints) {
    // ABOP Fig 1.24a after one step: F[+F]F[-F]F with delta = 25.7 degrees.
    // sin 25.7 = 0.4336591, cos 25.7 = 0.9010770.
    lsys::Result<Grammar> g = lsys::parseGrammarFile(SYLVA_EXAMPLES_DIR "/abop/fig1_24a.lsys");
    ASSERT_TRUE(g.ok());
    lsys::DeriveOptions d;
    d.steps = 1;
    lsys::Result<LString> s = lsys::derive(*g.value, d);
    ASSERT_TRUE(s.ok());
    Plant p = interpretOk(*s.value, *g.value);
    const Skeleton& k = p.skeleton;
    ASSERT_EQ(k.size(), 5u);
    EXPECT_VEC_NEAR(tipPos(p, 0), 0, 1, 0, kTol);
    EXPECT_VEC_NEAR(tipPos(p, 1), -0.4336591, 1.9010770, 0, kTol);  // the left branch
    EXPECT_VEC_NEAR(tipPos(p, 2), 0, 2, 0, kTol);
    EXPECT_VEC_NEAR(tipPos(p, 3), 0.4336591, 2.9010770, 0, kTol);  // the right branch
    EXPECT_VEC_NEAR(tipPos(p, 4), 0, 3, 0, kTol);
    EXPECT_EQ(k.parent, (std::vector<int32_t>{-1, 0, 0, 2, 2}));
    EXPECT_EQ(k.order, (std::vector<uint16_t>{0, 1, 0, 1, 0}));
    EXPECT_EQ(k.depth, (std::vector<uint32_t>{0, 1, 1, 2, 2}));
    // Modules: F0 [1 +2 F3 ]4 F5 [6 -7 F8 ]9 F10.
    EXPECT_EQ(k.module, (std::vector<uint32_t>{0, 3, 5, 8, 10}));
    // Bounds: x from -0.434 to 0.434, y from 0 to 3, widened by the radius 0.5.
    EXPECT_NEAR(p.boundsMin.x, -0.4336591 - 0.5, kTol);
    EXPECT_NEAR(p.boundsMax.y, 3.5, kTol);
}

TEST(TurtleGeometry, TransformsAreConsistent) {
    // restWorld[parent] * restLocal = restWorld, inverse bind * restWorld = identity, as
    // matrices; restLocalTransforms gives restLocal of every bone.
    Plant p = plantOf("F[&(30)F/(20)F[^(40)F]-F]\\(60)F+F");
    const Skeleton& k = p.skeleton;
    ASSERT_EQ(k.size(), 7u);
    std::vector<Rigid> local;
    std::vector<Transform> ib;
    restLocalTransforms(k, local);
    inverseBindMatrices(k, ib);
    ASSERT_EQ(local.size(), k.size());
    ASSERT_EQ(ib.size(), k.size());
    for (size_t b = 0; b < k.size(); ++b) {
        const Transform w = toMatrix(k.restWorld[b]);
        const Transform l = toMatrix(restLocal(k, b));
        EXPECT_EQ(toMatrix(local[b]).m, l.m) << "bone " << b;
        const Transform pw = k.parent[b] < 0 ? Transform{} : toMatrix(k.restWorld[k.parent[b]]);
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c) {
                double v = 0, comp = 0;
                for (int j = 0; j < 4; ++j) {
                    v += ib[b].m[j * 4 + r] * w.m[c * 4 + j];
                    comp += pw.m[j * 4 + r] * l.m[c * 4 + j];
                }
                EXPECT_NEAR(v, r == c ? 1 : 0, kTol) << "bone " << b;
                EXPECT_NEAR(comp, w.m[c * 4 + r], kTol) << "bone " << b;
            }
        EXPECT_EQ(ib[b].m[3], 0.0f);  // exactly affine, as glTF requires
        EXPECT_EQ(ib[b].m[15], 1.0f);
    }
}

TEST(TurtleGeometry, RestLocalOfATurnIsAQuarterTurnAboutU) {
    // F+F at 90 degrees: bone 1 starts one up from bone 0 and is turned 90 degrees about U
    // (+Z): relative to bone 0 (identity at the origin) its rest transform is the quaternion
    // (0, 0, sin 45, cos 45) with translation (0, 1, 0); its inverse bind matrix sends its
    // base (0, 1, 0) to the origin and its tip (-1, 1, 0) to (0, 1, 0) in bone space.
    Plant p = plantOf("F+F", "angle increment: 90\n");
    ASSERT_EQ(p.skeleton.size(), 2u);
    const double h = std::sqrt(0.5);
    const Rigid l = restLocal(p.skeleton, 1);
    EXPECT_NEAR(l.rotation.x, 0, kTol);
    EXPECT_NEAR(l.rotation.y, 0, kTol);
    EXPECT_NEAR(l.rotation.z, h, kTol);
    EXPECT_NEAR(l.rotation.w, h, kTol);
    EXPECT_NEAR(l.translation.x, 0, kTol);
    EXPECT_NEAR(l.translation.y, 1, kTol);
    EXPECT_NEAR(l.translation.z, 0, kTol);
    const Rigid root = restLocal(p.skeleton, 0);  // a root's local transform is its world one
    EXPECT_EQ(root.rotation.w, p.skeleton.restWorld[0].rotation.w);
    EXPECT_EQ(root.translation.y, p.skeleton.restWorld[0].translation.y);
    const Rigid inv = inverse(p.skeleton.restWorld[1]);
    const Vec3 base = transformPoint(inv, Vec3{0, 1, 0}), tip = transformPoint(inv, {-1, 1, 0});
    EXPECT_VEC_NEAR((D3{base.x, base.y, base.z}), 0, 0, 0, kTol);
    EXPECT_VEC_NEAR((D3{tip.x, tip.y, tip.z}), 0, 1, 0, kTol);
}

TEST(RigidTransforms, ComposeInverseAndMatricesAgree) {
    // a: 90 degrees about Z, then (1, 2, 3); b: 90 degrees about X, then (0, 0, 1).
    const float h = static_cast<float>(std::sqrt(0.5));
    const Rigid a{Quat{0, 0, h, h}, Vec3{1, 2, 3}};
    const Rigid b{Quat{h, 0, 0, h}, Vec3{0, 0, 1}};
    // b sends (0, 1, 0) to (0, 0, 1) + (0, 0, 1) = (0, 0, 2); a sends that to (1, 2, 5).
    const Vec3 v = transformPoint(compose(a, b), Vec3{0, 1, 0});
    EXPECT_VEC_NEAR((D3{v.x, v.y, v.z}), 1, 2, 5, kTol);
    const Vec3 r = rotate(a.rotation, Vec3{1, 0, 0});  // X turns to Y
    EXPECT_VEC_NEAR((D3{r.x, r.y, r.z}), 0, 1, 0, kTol);
    const Vec3 back = transformPoint(inverse(a), Vec3{1, 3, 3});  // (0,1,0) rotated to (-1,0,0)
    EXPECT_VEC_NEAR((D3{back.x, back.y, back.z}), 1, 0, 0, kTol);
    // The matrix of a: columns Y, -X, Z and the translation.
    const Transform m = toMatrix(a);
    EXPECT_VEC_NEAR(column(m, 0), 0, 1, 0, kTol);
    EXPECT_VEC_NEAR(column(m, 1), -1, 0, 0, kTol);
    EXPECT_VEC_NEAR(column(m, 2), 0, 0, 1, kTol);
    EXPECT_VEC_NEAR(column(m, 3), 1, 2, 3, kTol);
    EXPECT_EQ(m.m[15], 1.0f);
    // And back: toRigid recovers the quaternion (w >= 0) and the translation.
    const Rigid a2 = toRigid(m);
    EXPECT_NEAR(a2.rotation.z, h, kTol);
    EXPECT_NEAR(a2.rotation.w, h, kTol);
    EXPECT_NEAR(a2.rotation.x, 0, kTol);
    EXPECT_EQ(a2.translation.z, 3.0f);
    // A half turn about Y (trace -1: Shepperd's second branch).
    Transform half;
    half.m[0] = -1, half.m[10] = -1;
    const Rigid hy = toRigid(half);
    EXPECT_NEAR(std::fabs(hy.rotation.y), 1, kTol);
    EXPECT_NEAR(hy.rotation.w, 0, kTol);
}

TEST(TurtleSkeleton, StoresFiftySixBytesABone) {
    // What makes a million-bone plant cheap to build (the target: under 0.1 s): one 28-byte rigid
    // rest transform and eight small per-bone values; nothing per bone is derived and stored.
    Plant p = plantOf("FFF[+F]F");
    const Skeleton& k = p.skeleton;
    ASSERT_EQ(k.size(), 5u);
    EXPECT_EQ(sizeof(Rigid), 28u);
    const size_t perBone = sizeof(k.parent[0]) + sizeof(k.restWorld[0]) + sizeof(k.length[0]) +
                           sizeof(k.radiusBase[0]) + sizeof(k.radiusTip[0]) + sizeof(k.order[0]) +
                           sizeof(k.depth[0]) + sizeof(k.material[0]) + sizeof(k.module[0]);
    EXPECT_EQ(perBone, 56u);
    EXPECT_EQ(k.restWorld.size(), k.size());
    EXPECT_EQ(k.module.size(), k.size());
}

TEST(TurtleGeometry, DollarRollsLHorizontal) {
    Plant p = plantOf("&(30)/(50)+(20)$F");
    const Transform t = toMatrix(p.skeleton.restWorld[0]);
    D3 x = column(t, 0), z = column(t, 2);
    EXPECT_NEAR(x.y, 0, kTol);  // L = -X is horizontal
    EXPECT_GT(z.y, 0);          // U points up
    // H is what the rotations before made it: $ does not change the heading.
    Plant q = plantOf("&(30)/(50)+(20)F");
    EXPECT_VEC_NEAR(heading(p, 0), heading(q, 0).x, heading(q, 0).y, heading(q, 0).z, kTol);
}

TEST(TurtleGeometry, SetHeadingAndPosition) {
    Plant p = plantOf("@R(1,0,0)F@R(0,0,2,0,1,0)F@M(3,4,5)F");
    ASSERT_EQ(p.skeleton.size(), 3u);
    EXPECT_VEC_NEAR(tipPos(p, 0), 1, 0, 0, kTol);
    EXPECT_VEC_NEAR(heading(p, 1), 0, 0, 1, kTol);
    EXPECT_VEC_NEAR(column(p.skeleton.restWorld[1], 2), 0, 1, 0, kTol);  // U as given
    EXPECT_VEC_NEAR(basePos(p, 2), 3, 4, 5, kTol);
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, 0, -1}));
}

TEST(TurtleGeometry, ScaleMultipliesSteps) {
    InterpretOptions o;
    o.scaleMultiplier = 0.5;
    Plant p = plantOf("@D(2)F(3)@DdF@DiF@Di(1)F", "", o);
    ASSERT_EQ(p.skeleton.size(), 4u);
    EXPECT_NEAR(p.skeleton.length[0], 6, kTol);
    EXPECT_NEAR(p.skeleton.length[1], 4, kTol);  // 2 / 0.5
    EXPECT_NEAR(p.skeleton.length[2], 2, kTol);  // 4 * 0.5
    EXPECT_NEAR(p.skeleton.length[3], 1, kTol);
}

// ---- Tropism -------------------------------------------------------------------------------

TEST(TurtleTropism, HeadingAfterOneFFollowsTheFormula) {
    // ABOP 2.2: alpha = e |H x T|. H = +Y, T = (1,1,0): H x T = (0,0,-1), |H x T| = 1, so with
    // e = 0.5 the heading turns 0.5 rad toward +X: H' = (sin 0.5, cos 0.5, 0) =
    // (0.4794255, 0.8775826, 0).
    InterpretOptions o;
    o.tropismDirection = std::array<double, 3>{1, 1, 0};
    o.elasticity = 0.5;
    Plant p = plantOf("FF", "", o);
    ASSERT_EQ(p.skeleton.size(), 2u);
    EXPECT_VEC_NEAR(heading(p, 0), 0, 1, 0, kTol);  // the first segment is drawn before
    EXPECT_VEC_NEAR(heading(p, 1), 0.4794255, 0.8775826, 0, kTol);
    EXPECT_VEC_NEAR(basePos(p, 1), 0, 1, 0, kTol);
    // U stays +Z (the rotation axis); L turns with H.
    EXPECT_VEC_NEAR(column(p.skeleton.restWorld[1], 2), 0, 0, 1, kTol);
}

TEST(TurtleTropism, AngleScalesWithSinOfTheAngleToT) {
    // T = (0,-1,0) from the grammar file, e = 0.2; after &(90) H = (0,0,-1) is perpendicular
    // to T, alpha = 0.2. After the second F, H is 0.2 rad from the first H: angle to T is
    // 90 - 11.459 degrees, |H x T| = cos 0.2, alpha = 0.2 cos 0.2 = 0.1960133.
    Plant p = plantOf("&(90)FFF", "tropism direction: 0,-1,0\nelasticity: 0.2\n");
    ASSERT_EQ(p.skeleton.size(), 3u);
    EXPECT_VEC_NEAR(heading(p, 1), 0, -std::sin(0.2), -std::cos(0.2), kTol);
    double a = 0.2 + 0.2 * std::cos(0.2);
    EXPECT_VEC_NEAR(heading(p, 2), 0, -std::sin(a), -std::cos(a), kTol);
}

TEST(TurtleTropism, ElasticityModuleOverrides) {
    // T = +X, e = 0.5 outside; @Ts(1, 0) sets e = 0 inside the branch. Inside, H stays +Y:
    // with e = 0.5 the second bone would have turned 0.5 rad toward +X.
    InterpretOptions o;
    o.tropismDirection = std::array<double, 3>{1, 0, 0};
    o.elasticity = 0.5;
    Plant p = plantOf("[@Ts(1,0)FF]FF", "", o);
    ASSERT_EQ(p.skeleton.size(), 4u);
    EXPECT_VEC_NEAR(heading(p, 1), 0, 1, 0, kTol);
    // After `]` the outer e = 0.5 is back: the third bone is drawn before tropism bends it
    // (+Y), the fourth after one bend of alpha = e |H x T| = 0.5 |(0,1,0) x (1,0,0)| = 0.5 rad
    // toward +X: (sin 0.5, cos 0.5, 0). Had e = 0 leaked out of the branch it would be +Y.
    EXPECT_VEC_NEAR(heading(p, 2), 0, 1, 0, kTol);
    EXPECT_VEC_NEAR(heading(p, 3), 0.4794255, 0.8775826, 0, kTol);
}

// ---- Skeleton ------------------------------------------------------------------------------

TEST(TurtleSkeleton, BranchParents) {
    Plant p = plantOf("F[F]F");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, 0, 0}));
    EXPECT_EQ(p.skeleton.order, (std::vector<uint16_t>{0, 1, 0}));
    EXPECT_EQ(p.skeleton.depth, (std::vector<uint32_t>{0, 1, 1}));
}

TEST(TurtleSkeleton, NestedBranchParents) {
    // F0 [ +F1 [ -F2 ] F3 ] F4
    Plant p = plantOf("F[+F[-F]F]F");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, 0, 1, 1, 0}));
    EXPECT_EQ(p.skeleton.order, (std::vector<uint16_t>{0, 1, 2, 1, 0}));
    EXPECT_EQ(p.skeleton.depth, (std::vector<uint32_t>{0, 1, 2, 2, 1}));
}

TEST(TurtleSkeleton, JumpStartsANewRoot) {
    Plant p = plantOf("FfF");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, -1}));
    EXPECT_EQ(p.skeleton.depth, (std::vector<uint32_t>{0, 0}));
    EXPECT_VEC_NEAR(basePos(p, 1), 0, 2, 0, kTol);
    EXPECT_EQ(p.skeleton.module, (std::vector<uint32_t>{0, 2}));
}

TEST(TurtleSkeleton, MoveToStartsANewRoot) {
    Plant p = plantOf("F@M(0,5,0)F");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, -1}));
    EXPECT_VEC_NEAR(basePos(p, 1), 0, 5, 0, kTol);
}

TEST(TurtleSkeleton, BranchAfterAJumpHangsOnTheNewRoot) {
    // F0 f F1 [ F2 ] G3: a jump only cuts the path it is on.
    Plant p = plantOf("FfF[F]G");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, -1, 1, 1}));
    EXPECT_EQ(p.skeleton.depth, (std::vector<uint32_t>{0, 0, 1, 1}));
}

TEST(TurtleSkeleton, RadiiFromWidths) {
    // Widths 2, 1, 1.5 (# adds the increment 0.5): radii are half the width; a bone's tip
    // takes the radius at which the next segment on its axis begins.
    Plant p = plantOf("!(2)F!(1)F#F", "line width increment: 0.5\n");
    const Skeleton& k = p.skeleton;
    ASSERT_EQ(k.size(), 3u);
    EXPECT_EQ(k.radiusBase, (std::vector<float>{1.0f, 0.5f, 0.75f}));
    EXPECT_EQ(k.radiusTip, (std::vector<float>{0.5f, 0.75f, 0.75f}));
    // ! without a parameter takes the increment away; a branch does not set the tip.
    p = plantOf("#(3)F[!F]!F", "line width increment: 1\n");
    EXPECT_EQ(p.skeleton.radiusBase, (std::vector<float>{1.5f, 1.0f, 1.0f}));
    EXPECT_EQ(p.skeleton.radiusTip, (std::vector<float>{1.0f, 1.0f, 1.0f}));
}

TEST(TurtleSkeleton, LineWidthScaleTurnsWidthUnitsIntoWorldUnits) {
    // `line width scale: s` (or InterpretOptions::lineWidthScale, which wins) multiplies every
    // width: !(10) at scale 0.02 is a tube of diameter 0.2, radius 0.1; a sphere without a
    // diameter takes the scaled width, one with a diameter keeps it.
    Plant p = plantOf("!(10)F@O@O(3)", "line width scale: 0.02\n");
    ASSERT_EQ(p.skeleton.size(), 1u);
    EXPECT_FLOAT_EQ(p.skeleton.radiusBase[0], 0.1f);
    ASSERT_EQ(p.organs.size(), 2u);
    EXPECT_FLOAT_EQ(p.organs.scale[0].x, 0.2f);
    EXPECT_FLOAT_EQ(p.organs.scale[1].x, 3.0f);
    InterpretOptions o;
    o.lineWidthScale = 0.5;
    Plant q = plantOf("!(10)F", "line width scale: 0.02\n", o);
    EXPECT_FLOAT_EQ(q.skeleton.radiusBase[0], 2.5f);
}

TEST(TurtleSkeleton, MaterialFromColor) {
    // cpfg's initial color is 128; ; and , step by the increment or set.
    Plant p = plantOf("F;F,,F;(7)F");
    EXPECT_EQ(p.skeleton.material, (std::vector<uint16_t>{128, 129, 127, 7}));
    p = plantOf("F;F", "initial color: 2\ncolor increment: 3\n");
    EXPECT_EQ(p.skeleton.material, (std::vector<uint16_t>{2, 5}));
}

TEST(TurtleSkeleton, CutStopsTheBranch) {
    // F0 [ +F1 % F F [F] ] F2: the cut skips to the `]` closing its branch.
    Plant p = plantOf("F[+F%FF[F]]F");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, 0, 0}));
    EXPECT_EQ(p.skeleton.module, (std::vector<uint32_t>{0, 3, 11}));
    // On the main axis it stops the string.
    p = plantOf("FF%F[F]F");
    EXPECT_EQ(p.skeleton.size(), 2u);
}

TEST(TurtleSkeleton, UnknownSymbolsAreIgnored) {
    Plant p = plantOf("FA(1,2)BF");
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, 0}));
}

// ---- Organs --------------------------------------------------------------------------------

TEST(TurtleOrgans, AttachToTheCurrentBone) {
    // @O before any bone hangs on -1; the polygon begun after F0 hangs on bone 0; the sphere,
    // disc and surface after F1 on bone 1.
    Plant p = plantOf("@O(1)F[{.f.+(90)f.}]F@O(2)@c~l(3)", "angle increment: 90\n");
    const Organs& o = p.organs;
    ASSERT_EQ(o.size(), 5u);
    EXPECT_EQ(o.kind,
              (std::vector<OrganKind>{OrganKind::Sphere, OrganKind::Polygon, OrganKind::Sphere,
                                      OrganKind::Disc, OrganKind::Surface}));
    EXPECT_EQ(o.bone, (std::vector<int32_t>{-1, 0, 1, 1, 1}));
    EXPECT_EQ(o.vertexStart, (std::vector<uint32_t>{0, 0, 3, 3, 3, 3}));
    ASSERT_EQ(o.polygonVertices.size(), 3u);
    // Vertices: (0,1,0), then f to (0,2,0), then + turns toward -X and f to (-1,2,0).
    EXPECT_NEAR(o.polygonVertices[0].y, 1, kTol);
    EXPECT_NEAR(o.polygonVertices[1].y, 2, kTol);
    EXPECT_NEAR(o.polygonVertices[2].x, -1, kTol);
    EXPECT_NEAR(o.polygonVertices[2].y, 2, kTol);
    EXPECT_NEAR(o.scale[2].x, 2, kTol);  // @O(2)
    EXPECT_NEAR(o.scale[3].x, 1, kTol);  // @c: the line width
    EXPECT_NEAR(o.scale[4].z, 3, kTol);  // ~l(3)
    ASSERT_EQ(p.surfaceNames, (std::vector<std::string>{"l"}));
    EXPECT_EQ(o.surface[4], 0u);
    EXPECT_NEAR(o.frame[2].translation.y, 2, kTol);  // drawn at the tip of bone 1
    // f inside the polygon does not cut the skeleton.
    EXPECT_EQ(p.skeleton.parent, (std::vector<int32_t>{-1, 0}));
}

TEST(TurtleOrgans, NestedPolygonsAndNoBonesInside) {
    // The inner polygon closes first; F inside a polygon records a vertex and draws no bone;
    // the `.` right after an f or F repeats its vertex and is dropped.
    Plant p = plantOf("{.F{.f.f.}F.}", "");
    const Organs& o = p.organs;
    ASSERT_EQ(o.size(), 2u);
    EXPECT_EQ(p.skeleton.size(), 0u);
    EXPECT_EQ(o.vertexStart, (std::vector<uint32_t>{0, 3, 6}));
    // Inner: (0,1), (0,2), (0,3). Outer: (0,0), (0,1) from F, (0,4) from F.
    EXPECT_NEAR(o.polygonVertices[0].y, 1, kTol);
    EXPECT_NEAR(o.polygonVertices[2].y, 3, kTol);
    EXPECT_NEAR(o.polygonVertices[3].y, 0, kTol);
    EXPECT_NEAR(o.polygonVertices[4].y, 1, kTol);
    EXPECT_NEAR(o.polygonVertices[5].y, 4, kTol);
}

TEST(TurtleOrgans, PolygonBackOnItsFirstVertexDropsTheRepeat) {
    // ABOP Fig 1.27's leaf style: the last f returns to the start.
    Plant p = plantOf("{.f+f+f+f}", "angle increment: 90\n");
    EXPECT_EQ(p.organs.vertexStart, (std::vector<uint32_t>{0, 4}));
}

// ---- Query hook ----------------------------------------------------------------------------

TEST(TurtleQuery, FillsPositionAndFrameAfterAStep) {
    Grammar g = axiomGrammar("F+F?P(0,0,0)?H(0,0)?L(0,0,0)?U(0,0,0)", "angle increment: 90\n");
    LString s = g.axiom;
    makeQueryHook(g)(s, 0);
    auto pp = s.paramsOf(3);
    EXPECT_NEAR(pp[0], -1, 1e-12);
    EXPECT_NEAR(pp[1], 1, 1e-12);
    EXPECT_NEAR(pp[2], 0, 1e-12);
    auto h = s.paramsOf(4);
    ASSERT_EQ(h.size(), 2u);
    EXPECT_NEAR(h[0], -1, 1e-12);
    EXPECT_NEAR(h[1], 0, 1e-12);
    auto l = s.paramsOf(5);
    EXPECT_NEAR(l[1], -1, 1e-12);  // L turned from -X to -Y
    auto u = s.paramsOf(6);
    EXPECT_NEAR(u[2], 1, 1e-12);
}

TEST(TurtleQuery, EnvironmentSensitiveGrowthThroughTheDerivation) {
    // A grows while the queried height is below 2: step 0 fills ?P = (0,0,0); A -> FA twice
    // (heights 1, 2), then A -> B. Without the hook ?P stays 0 and A grows every step.
    Grammar g = parseOk(
        "lsystem: 1\nderivation length: 5\naxiom: A?P(0,0,0)\n"
        "A > ?P(x,y,z) : y < 2 --> FA\nA > ?P(x,y,z) : y >= 2 --> B\nendlsystem\n");
    lsys::DeriveOptions d;
    d.queryHook = makeQueryHook(g);
    lsys::Result<LString> s = lsys::derive(g, d);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(lsys::toText(*s.value, g), "FFB?P(0,2,0)");
    lsys::Result<LString> t = lsys::derive(g);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(lsys::toText(*t.value, g), "FFFFFA?P(0,0,0)");
}

// ---- Errors --------------------------------------------------------------------------------

std::string errorOf(const LString& s, const Grammar& g, const InterpretOptions& o = {}) {
    lsys::Result<Plant> p = interpret(s, g, o);
    EXPECT_FALSE(p.ok());
    EXPECT_EQ(p.diagnostics.size(), 1u);
    return p.diagnostics.empty() ? "" : p.diagnostics[0].message;
}

TEST(TurtleErrors, UnbalancedBracketNamesModuleAndSymbol) {
    // The parser refuses an unmatched `]`, so the string F[F]]F is built by hand.
    Grammar g = axiomGrammar("F[F]");
    LString s = g.axiom;
    s.push(lsys::kSymPop);
    s.push(s.sym[0]);
    std::string m = errorOf(s, g);
    EXPECT_NE(m.find("module 4"), std::string::npos) << m;
    EXPECT_NE(m.find("`]`"), std::string::npos) << m;
}

TEST(TurtleErrors, UnclosedPolygonNamesModuleAndSymbol) {
    Grammar g = axiomGrammar("FF{.f.f");
    std::string m = errorOf(g.axiom, g);
    EXPECT_NE(m.find("module 2"), std::string::npos) << m;
    EXPECT_NE(m.find("`{`"), std::string::npos) << m;
    EXPECT_NE(m.find("never closed"), std::string::npos) << m;
    Grammar h = axiomGrammar("F}");
    m = errorOf(h.axiom, h);
    EXPECT_NE(m.find("module 1"), std::string::npos) << m;
}

TEST(TurtleErrors, NaNAndInfiniteParameters) {
    Grammar g = axiomGrammar("F(1)+(2)F(3)");
    LString s = g.axiom;
    s.paramsOf(2)[0] = std::numeric_limits<double>::quiet_NaN();
    std::string m = errorOf(s, g);
    EXPECT_NE(m.find("module 2 (`F`)"), std::string::npos) << m;
    EXPECT_NE(m.find("NaN"), std::string::npos) << m;
    s = g.axiom;
    s.paramsOf(1)[0] = std::numeric_limits<double>::infinity();
    m = errorOf(s, g);
    EXPECT_NE(m.find("module 1 (`+`)"), std::string::npos) << m;
    EXPECT_NE(m.find("infinite"), std::string::npos) << m;
}

TEST(TurtleErrors, APositionBeyondFloatNamesTheModuleThatMadeIt) {
    // 3e38 + 3e38 = 6e38 > FLT_MAX (3.4028e38): the second F, module 1, goes beyond.
    Grammar g = axiomGrammar("F(3e38)F(3e38)F");
    std::string m = errorOf(g.axiom, g);
    EXPECT_NE(m.find("module 1 (`F`): the turtle moves to (0, 6e+38, 0)"), std::string::npos)
        << m;
    g = axiomGrammar("f(3e38)f(3e38)F");
    m = errorOf(g.axiom, g);
    EXPECT_NE(m.find("module 1 (`f`)"), std::string::npos) << m;
    // A width beyond float: the radius of module 1 is 0.5 * 1e39.
    g = axiomGrammar("!(1e39)F");
    m = errorOf(g.axiom, g);
    EXPECT_NE(m.find("module 1 (`F`): the segment's radius is 5e+38"), std::string::npos) << m;
}

TEST(TurtleErrors, SegmentLimit) {
    Grammar g = axiomGrammar("FFF");
    InterpretOptions o;
    o.maxSegments = 2;
    std::string m = errorOf(g.axiom, g, o);
    EXPECT_NE(m.find("module 2"), std::string::npos) << m;
    EXPECT_NE(m.find("more than 2 segments, the segment limit"), std::string::npos) << m;
    EXPECT_NE(m.find("--max-triangles"), std::string::npos) << m;
    o.maxSegments = 3;
    EXPECT_TRUE(interpret(g.axiom, g, o).ok());
}

}  // namespace
}  // namespace sylva::turtle
