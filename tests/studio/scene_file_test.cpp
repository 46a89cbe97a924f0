/// Scene files (studio/scene_file.h): every key lands in its struct field, the defaults hold
/// when a table is left out, and every kind of error is reported at its line and column, all
/// errors of a file together.

#include "studio/scene_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "process.h"

namespace {

namespace fs = std::filesystem;
using sylva::lsys::Diagnostic;
using sylva::lsys::Result;
using sylva::studio::parseScene;
using sylva::studio::SceneFile;
using sylva::testing::TempDirTest;
namespace render = sylva::render;

/// Parses `text` as the file "scene.toml" in `dir`.
Result<SceneFile> parse(const std::string& text, const fs::path& dir = SYLVA_EXAMPLES_DIR) {
    return parseScene(text, "scene.toml", dir);
}

/// The one error of a scene that should have exactly one, as `line:col: message`.
std::string onlyError(const std::string& text, const fs::path& dir = SYLVA_EXAMPLES_DIR) {
    Result<SceneFile> r = parse(text, dir);
    EXPECT_FALSE(r.ok());
    if (r.diagnostics.size() != 1) {
        ADD_FAILURE() << r.diagnostics.size() << " errors for:\n" << text;
        for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.message;
        return "";
    }
    const Diagnostic& d = r.diagnostics.front();
    EXPECT_EQ(d.file, "scene.toml");
    return std::to_string(d.line) + ":" + std::to_string(d.col) + ": " + d.message;
}

void expectVec3(const render::Vec3& v, float x, float y, float z) {
    EXPECT_FLOAT_EQ(v.x, x);
    EXPECT_FLOAT_EQ(v.y, y);
    EXPECT_FLOAT_EQ(v.z, z);
}

TEST(SceneFile, EmptyFileKeepsEveryDefault) {
    Result<SceneFile> r = parse("");
    ASSERT_TRUE(r.ok());
    const SceneFile& s = *r.value;
    ASSERT_EQ(s.plants.size(), 1u);
    EXPECT_TRUE(s.plants[0].request.file.empty());  // the built-in default tree
    EXPECT_EQ(s.plants[0].request.subdiv, 2);
    EXPECT_EQ(s.plants[0].request.sides, 8);
    EXPECT_FALSE(s.plants[0].request.steps);
    EXPECT_FALSE(s.camera.explicitPlacement);
    EXPECT_EQ(s.camera.view, render::View::ThreeQuarter);
    EXPECT_EQ(s.camera.projection, render::Camera::Projection::Perspective);
    EXPECT_EQ(s.settings.width, 1280);
    EXPECT_EQ(s.settings.height, 720);
    EXPECT_EQ(s.settings.spp, 16);
    EXPECT_EQ(s.exposure, 0);
    EXPECT_TRUE(s.output.empty());
    EXPECT_TRUE(s.instances.empty());
    EXPECT_TRUE(s.environment.ground.enabled);
    const render::Palette defaults = render::defaultPalette();
    ASSERT_EQ(s.palette.bark.size(), defaults.bark.size());
    ASSERT_EQ(s.palette.leaf.size(), defaults.leaf.size());
}

TEST(SceneFile, EveryKeyLandsInItsField) {
    const std::string text = R"(
[plant]
grammar = "abop/fig2_8.lsys"
steps = 3
seed = 11
subdiv = 1
sides = 6
width_scale = 0.5

[camera]
view = "ortho-side"
margin = 0.2

[sun]
azimuth = 200
elevation = 30.5
angular_radius = 2
intensity = 4
color = [1, 0.5, 0.25]

[sky]
kind = "gradient"
zenith = [0.1, 0.2, 0.3]
horizon = [0.4, 0.5, 0.6]
intensity = 0.9

[ground]
enabled = false
height = -1.5
color = [0.2, 0.3, 0.1]
variation = 0
haze_distance = -1

[render]
size = [320, 200]
spp = 3
bounces = 1
exposure = -1.5
output = "out/picture.exr"
threads = 2
aovs = true

[materials]
bark = [{ color = [0.5, 0.4, 0.3], specular = 0.2, roughness = 0.4, translucency = 0 }]
leaf = [{ color = [0.1, 0.6, 0.1], translucency = 0.5 }, { color = [0.6, 0.5, 0.1] }]
)";
    Result<SceneFile> r = parse(text, "/scenes/here");
    ASSERT_EQ(r.diagnostics.size(), 1u);  // the grammar is not in /scenes/here
    EXPECT_EQ(r.diagnostics[0].message, "no such grammar file: /scenes/here/abop/fig2_8.lsys");
    EXPECT_EQ(r.diagnostics[0].line, 3u);
    EXPECT_EQ(r.diagnostics[0].col, 11u);

    r = parse(text);  // relative to examples/, where the grammar is
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    const SceneFile& s = *r.value;
    ASSERT_EQ(s.plants.size(), 1u);
    const sylva::studio::PlantRequest& p = s.plants[0].request;
    EXPECT_EQ(p.file, (fs::path(SYLVA_EXAMPLES_DIR) / "abop/fig2_8.lsys").lexically_normal());
    EXPECT_EQ(p.steps, 3);
    EXPECT_EQ(p.seed, 11u);
    EXPECT_EQ(p.subdiv, 1);
    EXPECT_EQ(p.sides, 6);
    EXPECT_EQ(p.widthScale, 0.5);

    EXPECT_FALSE(s.camera.explicitPlacement);
    EXPECT_EQ(s.camera.view, render::View::Side);
    EXPECT_EQ(s.camera.projection, render::Camera::Projection::Orthographic);
    EXPECT_FLOAT_EQ(s.camera.margin, 0.2f);

    const render::Environment& e = s.environment;
    EXPECT_FLOAT_EQ(e.sun.azimuth, 200);
    EXPECT_FLOAT_EQ(e.sun.elevation, 30.5f);
    EXPECT_FLOAT_EQ(e.sun.angularRadius, 2);
    EXPECT_FLOAT_EQ(e.sun.intensity, 4);
    expectVec3(e.sun.color, 1, 0.5f, 0.25f);
    EXPECT_EQ(e.sky.kind, render::Sky::Kind::Gradient);
    expectVec3(e.sky.zenith, 0.1f, 0.2f, 0.3f);
    expectVec3(e.sky.horizon, 0.4f, 0.5f, 0.6f);
    EXPECT_FLOAT_EQ(e.sky.intensity, 0.9f);
    EXPECT_FALSE(e.ground.enabled);
    ASSERT_TRUE(e.ground.height);
    EXPECT_FLOAT_EQ(*e.ground.height, -1.5f);
    expectVec3(e.ground.color, 0.2f, 0.3f, 0.1f);
    EXPECT_FLOAT_EQ(e.ground.variation, 0);
    EXPECT_FLOAT_EQ(e.ground.hazeDistance, -1);

    EXPECT_EQ(s.settings.width, 320);
    EXPECT_EQ(s.settings.height, 200);
    EXPECT_EQ(s.settings.spp, 3);
    EXPECT_EQ(s.settings.bounces, 1);
    EXPECT_EQ(s.settings.threads, 2);
    EXPECT_TRUE(s.settings.aovs);
    EXPECT_FLOAT_EQ(s.exposure, -1.5f);
    EXPECT_EQ(s.output, (fs::path(SYLVA_EXAMPLES_DIR) / "out/picture.exr").lexically_normal());

    ASSERT_EQ(s.palette.bark.size(), 1u);
    expectVec3(s.palette.bark[0].color, 0.5f, 0.4f, 0.3f);
    EXPECT_FLOAT_EQ(s.palette.bark[0].specular, 0.2f);
    EXPECT_FLOAT_EQ(s.palette.bark[0].roughness, 0.4f);
    EXPECT_FLOAT_EQ(s.palette.bark[0].translucency, 0);
    ASSERT_EQ(s.palette.leaf.size(), 2u);
    expectVec3(s.palette.leaf[0].color, 0.1f, 0.6f, 0.1f);
    EXPECT_FLOAT_EQ(s.palette.leaf[0].translucency, 0.5f);
    // Keys left out keep the default material of the same index.
    const render::Palette defaults = render::defaultPalette();
    expectVec3(s.palette.leaf[1].color, 0.6f, 0.5f, 0.1f);
    EXPECT_FLOAT_EQ(s.palette.leaf[1].specular, defaults.leaf[1].specular);
    EXPECT_FLOAT_EQ(s.palette.leaf[1].roughness, defaults.leaf[1].roughness);
    EXPECT_FLOAT_EQ(s.palette.leaf[1].translucency, defaults.leaf[1].translucency);
    EXPECT_FLOAT_EQ(s.palette.leaf[0].roughness, defaults.leaf[0].roughness);
}

TEST(SceneFile, ExplicitCamera) {
    Result<SceneFile> r = parse(R"([camera]
projection = "orthographic"
position = [1, 2, 3]
target = [1, 2, 0]
up = [1, 0, 0]
height = 7.5
)");
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    const sylva::studio::SceneCamera& c = r.value->camera;
    EXPECT_TRUE(c.explicitPlacement);
    EXPECT_EQ(c.camera.projection, render::Camera::Projection::Orthographic);
    expectVec3(c.camera.position, 1, 2, 3);
    expectVec3(c.camera.target, 1, 2, 0);
    expectVec3(c.camera.up, 1, 0, 0);
    EXPECT_FLOAT_EQ(c.camera.height, 7.5f);

    r = parse("[camera]\nposition = [0, 1, 9]\ntarget = [0, 1, 0]\nfov = 50\n");
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    EXPECT_EQ(r.value->camera.camera.projection, render::Camera::Projection::Perspective);
    EXPECT_FLOAT_EQ(r.value->camera.camera.fovY, 50);
}

TEST(SceneFile, WidthAndHeightKeysAndScalarScale) {
    Result<SceneFile> r = parse("[render]\nwidth = 64\nheight = 48\n[sky]\nkind = \"constant\"\n");
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    EXPECT_EQ(r.value->settings.width, 64);
    EXPECT_EQ(r.value->settings.height, 48);
    EXPECT_EQ(r.value->environment.sky.kind, render::Sky::Kind::Constant);
}

TEST(SceneFile, InstanceTransformIsTranslationRotationScale) {
    // Rotation of 90 degrees about Y maps +X to -Z, +Z to +X; then scale, then translation.
    render::Transform t = sylva::studio::instanceTransform({10, 20, 30}, {0, 90, 0}, {2, 3, 4});
    const auto& m = t.m;
    auto apply = [&](float x, float y, float z) {
        return render::Vec3{m[0] * x + m[4] * y + m[8] * z + m[12],
                            m[1] * x + m[5] * y + m[9] * z + m[13],
                            m[2] * x + m[6] * y + m[10] * z + m[14]};
    };
    const render::Vec3 px = apply(1, 0, 0), py = apply(0, 1, 0), pz = apply(0, 0, 1);
    EXPECT_NEAR(px.x, 10, 1e-5);
    EXPECT_NEAR(px.y, 20, 1e-5);
    EXPECT_NEAR(px.z, 28, 1e-5);  // x scaled by 2, turned to -Z
    EXPECT_NEAR(py.x, 10, 1e-5);
    EXPECT_NEAR(py.y, 23, 1e-5);  // y scaled by 3
    EXPECT_NEAR(py.z, 30, 1e-5);
    EXPECT_NEAR(pz.x, 14, 1e-5);  // z scaled by 4, turned to +X
    EXPECT_NEAR(pz.y, 20, 1e-5);
    EXPECT_NEAR(pz.z, 30, 1e-5);
    EXPECT_EQ(m[3], 0);
    EXPECT_EQ(m[7], 0);
    EXPECT_EQ(m[11], 0);
    EXPECT_EQ(m[15], 1);

    // X first, then Y, then Z: (90, 0, 90) takes +Y to +Z (about X), then to +Z (about Z).
    t = sylva::studio::instanceTransform({0, 0, 0}, {90, 0, 90}, {1, 1, 1});
    EXPECT_NEAR(t.m[4], 0, 1e-6);
    EXPECT_NEAR(t.m[5], 0, 1e-6);
    EXPECT_NEAR(t.m[6], 1, 1e-6);
    // and +X to +Y (about Z only).
    EXPECT_NEAR(t.m[0], 0, 1e-6);
    EXPECT_NEAR(t.m[1], 1, 1e-6);
    EXPECT_NEAR(t.m[2], 0, 1e-6);
}

TEST(SceneFile, InstancesInBothSpellings) {
    Result<SceneFile> r = parse(R"(
instance = [{ translation = [1, 0, 0] }, { translation = [2, 0, 0], scale = 0.5 }]
)");
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    ASSERT_EQ(r.value->instances.size(), 2u);
    EXPECT_FLOAT_EQ(r.value->instances[0].transform.m[12], 1);
    EXPECT_FLOAT_EQ(r.value->instances[1].transform.m[12], 2);
    EXPECT_FLOAT_EQ(r.value->instances[1].transform.m[0], 0.5f);
    EXPECT_FLOAT_EQ(r.value->instances[1].transform.m[5], 0.5f);

    r = parse("[[instance]]\nscale = [1, 2, 3]\n[[instance]]\nrotation = [0, 0, 0]\n");
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    ASSERT_EQ(r.value->instances.size(), 2u);
    EXPECT_FLOAT_EQ(r.value->instances[0].transform.m[0], 1);
    EXPECT_FLOAT_EQ(r.value->instances[0].transform.m[5], 2);
    EXPECT_FLOAT_EQ(r.value->instances[0].transform.m[10], 3);
    EXPECT_EQ(r.value->instances[1].plant, 0u);
}

TEST(SceneFile, SeveralPlantsByName) {
    Result<SceneFile> r = parse(R"(
[[plant]]
name = "oak"
[[plant]]
name = "weed"
grammar = "abop/fig1_24a.lsys"
steps = 2

[[instance]]
plant = "weed"
[[instance]]
plant = "oak"
translation = [3, 0, 0]
)");
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    ASSERT_EQ(r.value->plants.size(), 2u);
    EXPECT_EQ(r.value->plants[0].name, "oak");
    EXPECT_TRUE(r.value->plants[0].request.file.empty());
    EXPECT_EQ(r.value->plants[1].request.steps, 2);
    ASSERT_EQ(r.value->instances.size(), 2u);
    EXPECT_EQ(r.value->instances[0].plant, 1u);
    EXPECT_EQ(r.value->instances[1].plant, 0u);
}

TEST(SceneFile, UnknownKeysWithASuggestion) {
    EXPECT_EQ(onlyError("[render]\nsize = [10, 10]\nsamples = 4\n"),
              "3:1: unknown key 'samples' in [render]; the keys are 'size', 'width', 'height', "
              "'spp', 'bounces', 'exposure', 'output', 'threads', 'aovs'");
    EXPECT_EQ(onlyError("[render]\n  sp = 4\n"),
              "2:3: unknown key 'sp' in [render]; did you mean 'spp'?");
    EXPECT_EQ(onlyError("[sun]\nelevaton = 3\n"),
              "2:1: unknown key 'elevaton' in [sun]; did you mean 'elevation'?");
    EXPECT_EQ(onlyError("[cammera]\nview = \"front\"\n"),
              "1:2: unknown key 'cammera' in the scene file; did you mean 'camera'?");
    EXPECT_EQ(onlyError("[materials]\nbark = [{ colour = [1, 1, 1] }]\n"),
              "2:11: unknown key 'colour' in materials.bark[0]; did you mean 'color'?");
    EXPECT_EQ(onlyError("[[instance]]\ntranslaton = [1, 2, 3]\n"),
              "2:1: unknown key 'translaton' in [[instance]]; did you mean 'translation'?");
    EXPECT_EQ(onlyError("[plant]\ngramar = \"x.lsys\"\n"),
              "2:1: unknown key 'gramar' in [plant]; did you mean 'grammar'?");
}

TEST(SceneFile, WrongTypes) {
    EXPECT_EQ(onlyError("[render]\nspp = \"16\"\n"),
              "2:7: render.spp must be an integer, not a string");
    EXPECT_EQ(onlyError("[render]\nspp = 2.5\n"),
              "2:7: render.spp must be an integer, not a floating-point number");
    EXPECT_EQ(onlyError("[sun]\nazimuth = \"east\"\n"),
              "2:11: sun.azimuth must be a number, not a string");
    EXPECT_EQ(onlyError("[ground]\nenabled = 1\n"),
              "2:11: ground.enabled must be true or false, not an integer");
    EXPECT_EQ(onlyError("[sun]\ncolor = [1, 1]\n"),
              "2:9: sun.color must be an array of three numbers, not 2");
    EXPECT_EQ(onlyError("[sun]\ncolor = [1, \"a\", 1]\n"),
              "2:13: sun.color must be a number, not a string");
    EXPECT_EQ(onlyError("camera = 3\n"), "1:10: [camera] must be a table, not an integer");
    EXPECT_EQ(onlyError("[render]\nsize = \"64x48\"\n"),
              "2:8: render.size must be an array [width, height], not a string");
    EXPECT_EQ(onlyError("[materials]\nbark = { color = [1, 1, 1] }\n"),
              "2:8: materials.bark must be an array of tables ({color = [r, g, b], ...}), not a "
              "table");
}

TEST(SceneFile, BadValues) {
    EXPECT_EQ(onlyError("[render]\nsize = [0, 10]\n"),
              "2:9: render.size width must be from 1 to 16384, not 0");
    EXPECT_EQ(onlyError("[render]\nsize = [20000, 10]\n"),
              "2:9: render.size width must be from 1 to 16384, not 20000");
    EXPECT_EQ(onlyError("[render]\nwidth = 10\nheight = 16385\n"),
              "3:10: render.height must be from 1 to 16384, not 16385");
    EXPECT_EQ(onlyError("[render]\nspp = 0\n"), "2:7: render.spp must be from 1 to 65536, not 0");
    EXPECT_EQ(onlyError("[render]\nbounces = 2\n"),
              "2:11: render.bounces must be from 0 to 1, not 2");
    EXPECT_EQ(onlyError("[sun]\nintensity = -1\n"),
              "2:13: sun.intensity must be zero or positive, not -1");
    EXPECT_EQ(onlyError("[sky]\nintensity = -0.5\n"),
              "2:13: sky.intensity must be zero or positive, not -0.5");
    EXPECT_EQ(onlyError("[sun]\nelevation = 91\n"),
              "2:13: sun.elevation must be from -90 to 90 degrees, not 91");
    EXPECT_EQ(onlyError("[sun]\nintensity = nan\n"), "2:13: sun.intensity must be a finite number");
    EXPECT_EQ(onlyError("[ground]\ncolor = [0.5, 1.5, 0]\n"),
              "2:15: ground.color must be from 0 to 1 (an albedo), not 1.5");
    EXPECT_EQ(onlyError("[materials]\nleaf = [{ specular = 2 }]\n"),
              "2:22: materials.leaf[0].specular must be from 0 to 1, not 2");
    EXPECT_EQ(onlyError("[materials]\nleaf = []\n"),
              "2:8: materials.leaf is empty: give at least one material, or leave it out for "
              "the default ones");
    EXPECT_EQ(onlyError("[[instance]]\nscale = 0\n"),
              "2:9: instance[0].scale must be positive and at most 1e6, not 0");
    // Bounds that keep every ray within what Embree traces, and values checked as the floats
    // they are stored in (FLT_MAX is 3.40282e+38).
    EXPECT_EQ(onlyError("[[instance]]\ntranslation = [0, 2e6, 0]\n"),
              "2:19: instance[0].translation must be from -1e6 to 1e6 (metres from the origin), "
              "not 2000000");
    EXPECT_EQ(onlyError("[camera]\nposition = [1e19, 1, 1]\ntarget = [0, 0, 0]\n"),
              "2:13: camera.position must be from -1e6 to 1e6 (metres from the origin), not "
              "1e+19");
    EXPECT_EQ(onlyError("[sun]\nintensity = 1e39\n"),
              "2:13: sun.intensity must be a finite 32-bit float (at most 3.40282e+38 in "
              "magnitude), not 1e+39");
    EXPECT_EQ(onlyError("[ground]\nhaze_distance = -1e39\n"),
              "2:17: ground.haze_distance must be a finite 32-bit float (at most 3.40282e+38 in "
              "magnitude), not -1e+39");
    EXPECT_EQ(onlyError("[plant]\nsides = 2\n"), "2:9: plant.sides must be from 3 to 64, not 2");
    EXPECT_EQ(onlyError("[plant]\nsubdiv = 5\n"), "2:10: plant.subdiv must be from 0 to 4, not 5");
    EXPECT_EQ(onlyError("[plant]\nwidth_scale = 0\n"),
              "2:15: plant.width_scale must be positive, not 0");
    EXPECT_EQ(onlyError("[plant]\ngrammar = \"nosuch.lsys\"\n"),
              "2:11: no such grammar file: " +
                  (fs::path(SYLVA_EXAMPLES_DIR) / "nosuch.lsys").lexically_normal().string());
    EXPECT_EQ(onlyError("[render]\noutput = \"picture.xyz\"\n"),
              "2:10: render.output: cannot write images of type '.xyz': the output must end in "
              ".png, .jpg, .jpeg, .tif, .tiff or .exr");
    EXPECT_EQ(onlyError("[sky]\nkind = \"cloudy\"\n"),
              "2:8: sky.kind must be \"gradient\" or \"constant\", not \"cloudy\"");
    EXPECT_EQ(onlyError("[sky]\nkind = \"constant\"\nzenith = [1, 1, 1]\n"),
              "3:10: sky.zenith is not used by a constant sky (its radiance is sky.horizon)");
}

TEST(SceneFile, CameraConflicts) {
    EXPECT_EQ(onlyError("[camera]\nview = \"diagonal\"\n"),
              "2:8: unknown view 'diagonal'; the views are front, side, top and three-quarter, "
              "each also with ortho- before it");
    EXPECT_EQ(onlyError("[camera]\nview = \"front\"\nposition = [0, 1, 5]\ntarget = [0, 1, 0]\n"),
              "2:8: camera.view frames the scene by itself: leave it out when the camera's "
              "position and target are given");
    EXPECT_EQ(onlyError("[camera]\nposition = [0, 1, 5]\n"),
              "2:12: camera.position needs camera.target");
    EXPECT_EQ(onlyError("[camera]\nposition = [0, 1, 5]\ntarget = [0, 1, 5]\n"),
              "3:10: camera.target is the camera's position");
    EXPECT_EQ(onlyError("[camera]\nposition = [0, 5, 0]\ntarget = [0, 0, 0]\n"),
              "3:10: camera.up is parallel to the view direction (or zero)");
    EXPECT_EQ(onlyError("[camera]\nview = \"ortho-front\"\nfov = 20\n"),
              "3:7: camera.fov is for a perspective view, not an ortho- view");
    EXPECT_EQ(onlyError("[camera]\nview = \"front\"\nheight = 3\n"),
              "3:10: camera.height is for an explicit camera (with position and target); a "
              "framed view takes its projection from its name (\"ortho-front\")");
    EXPECT_EQ(onlyError("[camera]\nposition = [0, 1, 5]\ntarget = [0, 1, 0]\nmargin = 0.1\n"),
              "4:10: camera.margin is for a framed view (camera.view), not an explicit camera");
    EXPECT_EQ(onlyError("[camera]\nposition = [0, 1, 5]\ntarget = [0, 1, 0]\nheight = 2\n"),
              "4:10: camera.height is for an orthographic camera (projection = "
              "\"orthographic\")");
    EXPECT_EQ(onlyError("[render]\nsize = [10, 10]\nwidth = 10\n"),
              "3:9: render.width and render.height repeat render.size: give one or the other");
}

TEST(SceneFile, PlantAndInstanceNames) {
    EXPECT_EQ(onlyError("[[plant]]\nname = \"a\"\n[[plant]]\nsteps = 2\n"),
              "3:1: each [[plant]] of a scene with several needs a name");
    EXPECT_EQ(onlyError("[[plant]]\nname = \"a\"\n[[plant]]\nname = \"a\"\n"),
              "3:1: two plants are named 'a'");
    EXPECT_EQ(onlyError("[[plant]]\nname = \"a\"\n[[plant]]\nname = \"b\"\n[[instance]]\n"
                        "translation = [0, 0, 0]\n"),
              "5:1: instance[0] needs plant = \"name\": the scene has 2 plants");
    EXPECT_EQ(onlyError("[plant]\nname = \"oak\"\n[[instance]]\nplant = \"elm\"\n"),
              "4:9: instance[0]: no plant is named 'elm'; the plants are 'oak'");
}

TEST(SceneFile, EveryErrorOfTheFileIsReported) {
    Result<SceneFile> r = parse(R"([render]
spp = 0
size = [0, 20000]
colour = 3
[sun]
intensity = -2
[plant]
grammar = "missing.lsys"
)");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 6u);
    // In the order of the file (toml++ keeps a table's keys sorted by name).
    std::vector<uint32_t> lines;
    for (const Diagnostic& d : r.diagnostics) {
        EXPECT_EQ(d.file, "scene.toml");
        EXPECT_GT(d.col, 0u);
        EXPECT_FALSE(d.lineText.empty());
        lines.push_back(d.line);
    }
    EXPECT_EQ(lines, (std::vector<uint32_t>{2, 3, 3, 4, 6, 8}));
    EXPECT_EQ(r.diagnostics[0].lineText, "spp = 0");
}

TEST(SceneFile, SyntaxErrorHasItsPosition) {
    Result<SceneFile> r = parse("[render]\nspp = = 3\n");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_EQ(r.diagnostics[0].file, "scene.toml");
    EXPECT_EQ(r.diagnostics[0].line, 2u);
    EXPECT_GT(r.diagnostics[0].col, 0u);
    EXPECT_FALSE(r.diagnostics[0].message.empty());
}

class SceneFileOnDisk : public TempDirTest {};

TEST_F(SceneFileOnDisk, PathsResolveAgainstTheSceneFilesFolder) {
    write("tree.lsys", "axiom: F\n");
    fs::create_directory(dir_ / "sub");
    const std::string scene = write("sub/scene.toml",
                                    "[plant]\ngrammar = \"../tree.lsys\"\n[render]\n"
                                    "output = \"pic.png\"\n");
    Result<SceneFile> r = sylva::studio::readSceneFile(scene);
    ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    EXPECT_EQ(fs::path(r.value->plants[0].request.file), (dir_ / "tree.lsys").lexically_normal());
    EXPECT_EQ(fs::path(r.value->output), (dir_ / "sub/pic.png").lexically_normal());
}

TEST_F(SceneFileOnDisk, MissingSceneFile) {
    Result<SceneFile> r = sylva::studio::readSceneFile(dir_ / "nosuch.toml");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_EQ(r.diagnostics[0].message, "no such scene file");
}

TEST(SceneFile, TheExampleScenesParse) {
    for (const char* name : {"default_tree.toml", "row.toml", "forest.toml", "abop_fig2_8.toml"}) {
        SCOPED_TRACE(name);
        Result<SceneFile> r =
            sylva::studio::readSceneFile(fs::path(SYLVA_EXAMPLES_DIR) / "scenes" / name);
        ASSERT_TRUE(r.ok()) << r.diagnostics.front().message;
    }
    Result<SceneFile> forest =
        sylva::studio::readSceneFile(fs::path(SYLVA_EXAMPLES_DIR) / "scenes/forest.toml");
    ASSERT_TRUE(forest.ok());
    EXPECT_EQ(forest.value->instances.size(), 1000u);
}

}  // namespace
