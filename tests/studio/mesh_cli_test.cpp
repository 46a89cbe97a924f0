/// End-to-end tests of `sylva mesh`: the binary runs as a user would run it, in a fresh
/// temporary directory per test, and each test checks its stdout, stderr, exit code and the
/// files it leaves in the output directory. The MeshThreejs tests load the written .glb with
/// three.js (scripts/threejs-check.sh); CTest labels them `turtle`, the others `studio`.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "process.h"

namespace {

namespace fs = std::filesystem;
using sylva::testing::contains;
using sylva::testing::lines;
using sylva::testing::lower;
using sylva::testing::readFile;
using sylva::testing::run;
using sylva::testing::RunResult;

/// Runs the sylva binary under test.
RunResult sylva(const std::vector<std::string>& args) { return run(SYLVA_BIN, args); }

uint32_t littleEndian32(const std::string& bytes, size_t at) {
    uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
}

/// The counts `sylva mesh --stats` writes to stderr (`bones: N`, `mesh: V vertices, T
/// triangles (...)`); empty when a line is missing.
struct MeshStats {
    std::optional<uint64_t> bones;
    std::optional<uint64_t> vertices;
    std::optional<uint64_t> triangles;
};

MeshStats parseStats(const std::string& err) {
    MeshStats s;
    for (const std::string& line : lines(err)) {
        unsigned long long a = 0, b = 0;
        if (std::sscanf(line.c_str(), "bones: %llu", &a) == 1) s.bones = a;
        if (std::sscanf(line.c_str(), "mesh: %llu vertices, %llu triangles", &a, &b) == 2) {
            s.vertices = a;
            s.triangles = b;
        }
    }
    return s;
}

const std::string kFig124a = std::string(SYLVA_EXAMPLES_DIR) + "/abop/fig1_24a.lsys";

/// Each test gets a fresh directory for its grammar and output files, removed afterwards.
class MeshCli : public sylva::testing::TempDirTest {
  protected:
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    /// The names of every entry in the test's directory (temporary files included).
    std::set<std::string> entries() const {
        std::set<std::string> names;
        for (const fs::directory_entry& e : fs::directory_iterator(dir_))
            names.insert(e.path().filename().string());
        return names;
    }
    static std::string list(const std::set<std::string>& names) {
        std::string s;
        for (const std::string& n : names) s += " " + n;
        return s;
    }
};

TEST_F(MeshCli, WritesABinaryGltfWithTheMagicAndVersion2) {
    const std::string out = path("plant.glb");
    const RunResult r = sylva({"mesh", kFig124a, "-n", "2", "-o", out});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "");  // nothing on stdout
    EXPECT_EQ(r.err, "");  // and, without --stats, nothing on stderr either
    ASSERT_TRUE(fs::is_regular_file(out));
    const std::string bytes = readFile(out);
    ASSERT_GE(bytes.size(), 20u);
    EXPECT_EQ(bytes.substr(0, 4), "glTF");
    EXPECT_EQ(littleEndian32(bytes, 4), 2u) << "glTF container version";
    EXPECT_EQ(littleEndian32(bytes, 8), bytes.size()) << "the header's length is the file's";
    EXPECT_EQ(bytes.substr(16, 4), "JSON") << "the first chunk is the JSON chunk";
    // Only the file: no temporary left beside it.
    EXPECT_EQ(entries(), std::set<std::string>{"plant.glb"}) << list(entries());
}

TEST_F(MeshCli, WritesAJsonGltfWithItsBinBeside) {
    const std::string out = path("plant.gltf");
    const RunResult r = sylva({"mesh", kFig124a, "-n", "2", "-o", out});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(entries(), (std::set<std::string>{"plant.bin", "plant.gltf"})) << list(entries());
    const std::string json = readFile(out);
    EXPECT_TRUE(contains(json, "\"plant.bin\"")) << "the .gltf names its .bin";
    EXPECT_TRUE(contains(json, "\"2.0\"")) << "asset version 2.0";
}

TEST_F(MeshCli, ObjHasVerticesNormalsUvsAndFacesInTheCountsStatsReports) {
    const std::string out = path("plant.obj");
    const RunResult r = sylva({"mesh", kFig124a, "-n", "2", "-o", out, "--stats"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(entries(), (std::set<std::string>{"plant.mtl", "plant.obj"})) << list(entries());

    const MeshStats stats = parseStats(r.err);
    ASSERT_TRUE(stats.bones && stats.vertices && stats.triangles) << "--stats wrote:\n" << r.err;
    EXPECT_EQ(*stats.bones, 25u) << "Fig 1.24a after 2 steps draws 25 segments";

    uint64_t v = 0, vn = 0, vt = 0, faces = 0, triangles = 0;
    std::string mtllib;
    std::set<std::string> used;
    bool badIndex = false;
    for (const std::string& line : lines(readFile(out))) {
        if (line.rfind("v ", 0) == 0)
            ++v;
        else if (line.rfind("vn ", 0) == 0)
            ++vn;
        else if (line.rfind("vt ", 0) == 0)
            ++vt;
        else if (line.rfind("mtllib ", 0) == 0)
            mtllib = line.substr(7);
        else if (line.rfind("usemtl ", 0) == 0)
            used.insert(line.substr(7));
        else if (line.rfind("f ", 0) == 0) {
            ++faces;
            std::istringstream in(line.substr(2));
            std::string corner;
            uint64_t corners = 0;
            while (in >> corner) {
                ++corners;
                // v/vt/vn, 1-based, each naming a vertex already written.
                const long long index = std::atoll(corner.c_str());
                if (index < 1 || static_cast<uint64_t>(index) > v) badIndex = true;
            }
            EXPECT_GE(corners, 3u) << line;
            if (corners >= 3) triangles += corners - 2;
        }
    }
    EXPECT_GT(v, 0u);
    EXPECT_GT(faces, 0u);
    EXPECT_EQ(v, *stats.vertices) << "v lines against --stats vertices";
    EXPECT_EQ(vn, v) << "one vn per vertex";
    EXPECT_EQ(vt, v) << "one vt per vertex";
    EXPECT_EQ(triangles, *stats.triangles) << "triangles of the f lines against --stats";
    EXPECT_FALSE(badIndex) << "an f line names a vertex that does not exist";

    // The .obj names its .mtl, and every material it uses is defined there.
    EXPECT_EQ(mtllib, "plant.mtl");
    ASSERT_FALSE(used.empty()) << "no usemtl group";
    std::set<std::string> defined;
    for (const std::string& line : lines(readFile(path("plant.mtl"))))
        if (line.rfind("newmtl ", 0) == 0) defined.insert(line.substr(7));
    for (const std::string& m : used) EXPECT_TRUE(defined.count(m)) << m << " is not in the .mtl";
}

TEST_F(MeshCli, GrammarErrorExitsWith2AndWritesNothing) {
    const std::string file = write("typo.lsys", "derivaton length: 3\naxiom: F\nF --> FF\n");
    const std::string out = path("plant.glb");
    const RunResult r = sylva({"mesh", file, "-o", out});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_TRUE(contains(r.err, file + ":1:1: error:")) << r.err;
    EXPECT_EQ(entries(), std::set<std::string>{"typo.lsys"}) << list(entries());
}

TEST_F(MeshCli, UnbalancedBracketReachedByTheTurtleExitsWith1NamingTheModule) {
    // The axiom's and the productions' brackets must balance, but a successor with both an
    // unmatched `]` and an unmatched `[` is accepted (docs/grammar.md): the homomorphism
    // turns `F A` into `F ] F [`, whose `]` (module 1) closes no branch.
    const std::string file =
        write("unbalanced.lsys", "axiom: F A\nhomomorphism\nA --> ]F[\nendlsystem\n");
    for (const char* name : {"plant.glb", "plant.gltf", "plant.obj"}) {
        SCOPED_TRACE(name);
        const RunResult r = sylva({"mesh", file, "-o", path(name)});
        EXPECT_EQ(r.exitCode, 1) << r.err;  // docs/cli.md: a string the turtle cannot build
        EXPECT_EQ(r.out, "");
        EXPECT_TRUE(contains(r.err, "error:")) << r.err;
        EXPECT_TRUE(contains(r.err, "module 1")) << "the module index: " << r.err;
        EXPECT_TRUE(contains(r.err, "`]`")) << "the symbol: " << r.err;
        EXPECT_TRUE(contains(lower(r.err), "unbalanced")) << r.err;
        // Nothing in the output directory, not even a temporary.
        EXPECT_EQ(entries(), std::set<std::string>{"unbalanced.lsys"}) << list(entries());
    }
}

TEST_F(MeshCli, PolygonNeverClosedExitsWith1NamingTheModule) {
    const std::string file = write("open.lsys", "axiom: F{.f.f.\nendlsystem\n");
    const RunResult r = sylva({"mesh", file, "-o", path("plant.glb")});
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_TRUE(contains(r.err, "module 1")) << r.err;
    EXPECT_TRUE(contains(r.err, "`{`")) << r.err;
    EXPECT_EQ(entries(), std::set<std::string>{"open.lsys"}) << list(entries());
}

TEST_F(MeshCli, MaxTrianglesLimitExitsWith1AndWritesNothing) {
    const RunResult r =
        sylva({"mesh", kFig124a, "-n", "2", "-o", path("plant.glb"), "--max-triangles", "10"});
    EXPECT_EQ(r.exitCode, 1) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_TRUE(contains(r.err, "10")) << r.err;
    EXPECT_TRUE(contains(r.err, "--max-triangles")) << r.err;
    EXPECT_TRUE(entries().empty()) << list(entries());
}

TEST_F(MeshCli, SubdivisionLevel5IsABadOptionWithExit2) {
    const RunResult r =
        sylva({"mesh", kFig124a, "-n", "2", "-o", path("plant.glb"), "--subdiv", "5"});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_TRUE(contains(r.err, "--subdiv")) << r.err;
    EXPECT_TRUE(entries().empty()) << list(entries());
}

TEST_F(MeshCli, FbxOutputIsRejectedWithExit2) {
    const RunResult r = sylva({"mesh", kFig124a, "-n", "2", "-o", path("plant.fbx")});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_TRUE(contains(r.err, "plant.fbx")) << r.err;
    EXPECT_TRUE(contains(r.err, ".glb")) << "the message lists the formats: " << r.err;
    EXPECT_TRUE(entries().empty()) << list(entries());
}

TEST_F(MeshCli, MissingGrammarFileExitsWith2) {
    const RunResult r = sylva({"mesh", path("none.lsys"), "-o", path("plant.glb")});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_TRUE(contains(r.err, "none.lsys")) << r.err;
    EXPECT_TRUE(entries().empty()) << list(entries());
}

/// Loads a .glb written by `sylva mesh` in three.js (GLTFLoader under Node) and checks the
/// skinned mesh and skeleton against counts derived from the grammar by hand (bones: the F
/// drawn outside polygons), which `--stats` must report too. three is installed from npm on first
/// use; a machine where that fails fails these tests (the script exits 77), never skips them.
class MeshThreejs : public MeshCli {
  protected:
    void loadInThreejs(const std::string& grammar, const std::vector<std::string>& options,
                       uint64_t bones, uint64_t roots, uint64_t skinnedMeshes) {
        const std::string out = path("plant.glb");
        std::vector<std::string> args = {"mesh", grammar, "-o", out, "--stats"};
        args.insert(args.end(), options.begin(), options.end());
        const RunResult r = sylva(args);
        ASSERT_EQ(r.exitCode, 0) << r.err;
        const MeshStats stats = parseStats(r.err);
        ASSERT_TRUE(stats.bones) << "--stats wrote:\n" << r.err;
        EXPECT_EQ(*stats.bones, bones) << r.err;
        const RunResult check =
            run("/bin/bash", {std::string(SYLVA_SOURCE_DIR) + "/scripts/threejs-check.sh", out,
                              "--bones", std::to_string(bones), "--roots", std::to_string(roots),
                              "--skinned-meshes", std::to_string(skinnedMeshes)});
        EXPECT_EQ(check.exitCode, 0)
            << (check.exitCode == 77 ? "three.js could not be installed\n" : "") << check.out
            << check.err;
        std::fputs(check.out.c_str(), stdout);
    }
};

TEST_F(MeshThreejs, Fig124aLoadsAsOneSkinnedMeshOnItsSkeleton) {
    // F --> F[+F]F[-F]F: 5 F a step, so 5^2 = 25 bones after 2 steps.
    loadInThreejs(kFig124a, {"-n", "2"}, 25, 1, 1);
}

TEST_F(MeshThreejs, AJumpStartsASecondRootBone) {
    // Segments drawn after an `f` jump start a new root: 5 bones, 2 roots.
    loadInThreejs(write("roots.lsys", "axiom: F[+F]F f F F\nendlsystem\n"), {}, 5, 2, 1);
}

TEST_F(MeshThreejs, TwoMaterialsAreTwoSkinnedMeshesOnOneSkeleton) {
    // A second color on the branch and a square leaf polygon (bark of two colors, one leaf
    // material): three makes one SkinnedMesh per glTF primitive, all on the one skeleton.
    loadInThreejs(write("colors.lsys", "axiom: F[+F;F]F{.+(90)f.+(90)f.+(90)f.}\nendlsystem\n"),
                  {"--subdiv", "1"}, 4, 1, 3);  // F, +F, ;F in the branch, F after it: 4 bones
}

}  // namespace
