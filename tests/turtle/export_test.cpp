// glTF and OBJ export of hand-built plants: round trip through tinygltf, files written
// whole or not at all, and the Khronos validator with zero errors and zero warnings. The
// output-file policy of turtle/atomic_file.h: modes kept, links followed, special files and
// read-only files refused, several files committed all or none. Exact checks throughout.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/turtle/cage_fixtures.h"
#include "turtle/atomic_file.h"
#include "turtle/export_gltf.h"
#include "turtle/export_obj.h"
#include "turtle/subdivide.h"

namespace sylva::turtle {
namespace {

namespace fs = std::filesystem;

/// A fresh empty directory under the system's temporary directory, removed at the end.
struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& name) {
        path = fs::temp_directory_path() / ("sylva_export_test_" + name + "_" +
                                            std::to_string(::getpid()));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
    std::vector<std::string> files() const {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(path)) out.push_back(e.path().filename());
        std::sort(out.begin(), out.end());
        return out;
    }
};

/// Three bones along +Y, a subdivided 8-sided tube around them, and a leaf on the last bone.
struct Sample {
    Plant plant = testing::chainPlant(3);
    SkinnedMesh mesh;
    size_t organStart = 0;
    Sample() {
        Cage cage = testing::tube(8, 4);
        lsys::Result<Refinement> r = buildRefinement(cage, 2);
        EXPECT_TRUE(r.ok());
        mesh = refine(cage, *r.value);
        organStart = mesh.triangleCount();
        appendMesh(mesh, testing::leafMesh(2.5f, 2, 0));
        // Bones 1 and 2 turned 90 degrees about Y (so bone 2 is not turned against bone 1).
        const float h = static_cast<float>(std::sqrt(0.5));
        plant.skeleton.restWorld[1].rotation = Quat{0, h, 0, h};
        plant.skeleton.restWorld[2].rotation = Quat{0, h, 0, h};
    }
    MeshExportOptions options() const {
        MeshExportOptions o;
        o.organTriangleStart = organStart;
        return o;
    }
};

const float* floatsOf(const tinygltf::Model& m, int accessor) {
    const tinygltf::Accessor& a = m.accessors[accessor];
    const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
    return reinterpret_cast<const float*>(m.buffers[v.buffer].data.data() + v.byteOffset +
                                          a.byteOffset);
}

void expectModelMatches(const tinygltf::Model& model, const Sample& s) {
    const size_t bones = s.plant.skeleton.size();
    ASSERT_EQ(model.meshes.size(), 1u);
    ASSERT_EQ(model.nodes.size(), bones + 1);
    ASSERT_EQ(model.skins.size(), 1u);
    EXPECT_EQ(model.skins[0].joints, (std::vector<int>{0, 1, 2}));
    // Hierarchy: 0 -> 1 -> 2, and the scene's roots are bone 0 and the mesh node.
    EXPECT_EQ(model.nodes[0].children, std::vector<int>{1});
    EXPECT_EQ(model.nodes[1].children, std::vector<int>{2});
    EXPECT_EQ(model.scenes[0].nodes, (std::vector<int>{0, 3}));
    EXPECT_EQ(model.nodes[3].mesh, 0);
    EXPECT_EQ(model.nodes[3].skin, 0);
    // Bone 2's rest transform: one up from bone 1, no rotation.
    ASSERT_EQ(model.nodes[2].translation.size(), 3u);
    EXPECT_DOUBLE_EQ(model.nodes[2].translation[1], 1.0);
    EXPECT_TRUE(model.nodes[2].rotation.empty());
    // Bone 1: 90 degrees about Y, as the quaternion (0, sin 45, 0, cos 45).
    ASSERT_EQ(model.nodes[1].rotation.size(), 4u);
    EXPECT_NEAR(model.nodes[1].rotation[1], std::sqrt(0.5), 1e-7);
    EXPECT_NEAR(model.nodes[1].rotation[3], std::sqrt(0.5), 1e-7);

    // Three primitives: bark 1 on the tube sides, bark 2 on its caps, leaf 0.
    const tinygltf::Mesh& mesh = model.meshes[0];
    ASSERT_EQ(mesh.primitives.size(), 3u);
    size_t triangles = 0;
    std::vector<std::string> names;
    for (const tinygltf::Primitive& p : mesh.primitives) {
        triangles += model.accessors[p.indices].count / 3;
        names.push_back(model.materials[p.material].name);
        EXPECT_EQ(model.accessors[p.attributes.at("POSITION")].count, s.mesh.vertexCount());
        EXPECT_EQ(model.accessors[p.attributes.at("JOINTS_0")].componentType,
                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
        EXPECT_EQ(model.accessors[p.attributes.at("WEIGHTS_0")].componentType,
                  TINYGLTF_COMPONENT_TYPE_FLOAT);
        EXPECT_EQ(p.attributes.count("NORMAL"), 1u);
        EXPECT_EQ(p.attributes.count("TEXCOORD_0"), 1u);
    }
    EXPECT_EQ(triangles, s.mesh.triangleCount());
    EXPECT_EQ(names, (std::vector<std::string>{"bark_1", "bark_2", "leaf_0"}));
    EXPECT_FALSE(model.materials[mesh.primitives[2].material].doubleSided);

    // POSITION values and bounds.
    const int pos = mesh.primitives[0].attributes.at("POSITION");
    const float* p = floatsOf(model, pos);
    for (size_t v : {size_t(0), s.mesh.vertexCount() / 2, s.mesh.vertexCount() - 1}) {
        EXPECT_EQ(p[3 * v], s.mesh.positions[v].x);
        EXPECT_EQ(p[3 * v + 1], s.mesh.positions[v].y);
        EXPECT_EQ(p[3 * v + 2], s.mesh.positions[v].z);
    }
    ASSERT_EQ(model.accessors[pos].maxValues.size(), 3u);
    EXPECT_NEAR(model.accessors[pos].maxValues[1], 3.0, 1e-6);  // the leaf's top: 2.5 + 0.5
    EXPECT_NEAR(model.accessors[pos].minValues[1], 0.0, 0.05);  // the bottom cap, shrunk
    // Inverse bind matrices: bone 2 at y = 2.
    const float* ibm = floatsOf(model, model.skins[0].inverseBindMatrices);
    EXPECT_EQ(model.accessors[model.skins[0].inverseBindMatrices].count, bones);
    EXPECT_EQ(ibm[16 * 2 + 13], -2.0f);
    EXPECT_EQ(ibm[16 * 2 + 15], 1.0f);
}

TEST(GltfExport, GlbRoundTripKeepsCountsAndValues) {
    TempDir dir("glb");
    Sample s;
    const fs::path file = dir.path / "plant.glb";
    std::vector<lsys::Diagnostic> e = writeGltf(file, s.plant, s.mesh, s.options());
    ASSERT_TRUE(e.empty()) << e[0].message;
    EXPECT_EQ(dir.files(), std::vector<std::string>{"plant.glb"});  // no temporary left
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, file.string())) << err;
    EXPECT_EQ(err, "");
    expectModelMatches(model, s);
}

TEST(GltfExport, GltfWritesItsBinBesideIt) {
    TempDir dir("gltf");
    Sample s;
    const fs::path file = dir.path / "tree.gltf";
    std::vector<lsys::Diagnostic> e = writeGltf(file, s.plant, s.mesh, s.options());
    ASSERT_TRUE(e.empty()) << e[0].message;
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"tree.bin", "tree.gltf"}));
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadASCIIFromFile(&model, &err, &warn, file.string())) << err;
    EXPECT_EQ(model.buffers[0].uri, "tree.bin");
    expectModelMatches(model, s);
}

TEST(GltfExport, BadMeshOrPathWritesNothing) {
    TempDir dir("bad");
    Sample s;
    SkinnedMesh broken = s.mesh;
    broken.indices[7] = uint32_t(broken.vertexCount());
    std::vector<lsys::Diagnostic> e = writeGltf(dir.path / "a.glb", s.plant, broken);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("past the"), std::string::npos) << e[0].message;
    EXPECT_EQ(e[0].file, (dir.path / "a.glb").string());

    SkinnedMesh unbound = s.mesh;
    unbound.joints[3][0] = 7;  // the skeleton has 3 bones
    e = writeGltf(dir.path / "b.glb", s.plant, unbound);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("bone 7"), std::string::npos) << e[0].message;

    e = writeGltf(dir.path / "missing" / "c.glb", s.plant, s.mesh);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("does not exist"), std::string::npos) << e[0].message;

    e = writeGltf(dir.path / "d.fbx", s.plant, s.mesh);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_TRUE(dir.files().empty());
}

TEST(GltfExport, WeightsAreRenormalisedAndUnusedJointsZeroed) {
    TempDir dir("weights");
    Sample s;
    s.mesh.weights[0] = {0.6f, 0.6f, 0, 0};  // sums to 1.2
    s.mesh.joints[0] = {1, 2, 2, 2};
    ASSERT_TRUE(writeGltf(dir.path / "w.glb", s.plant, s.mesh).empty());
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, (dir.path / "w.glb").string()));
    const tinygltf::Primitive& p = model.meshes[0].primitives[0];
    const float* w = floatsOf(model, p.attributes.at("WEIGHTS_0"));
    EXPECT_FLOAT_EQ(w[0], 0.5f);
    EXPECT_FLOAT_EQ(w[1], 0.5f);
    const tinygltf::Accessor& ja = model.accessors[p.attributes.at("JOINTS_0")];
    const tinygltf::BufferView& jv = model.bufferViews[ja.bufferView];
    const uint16_t* j = reinterpret_cast<const uint16_t*>(model.buffers[0].data.data() +
                                                          jv.byteOffset);
    EXPECT_EQ(j[0], 1);
    EXPECT_EQ(j[1], 2);
    EXPECT_EQ(j[2], 0);
    EXPECT_EQ(j[3], 0);
}

TEST(ObjExport, WritesVerticesFacesAndOneMaterialPerColor) {
    TempDir dir("obj");
    Sample s;
    std::vector<lsys::Diagnostic> e = writeObj(dir.path / "plant.obj", s.plant, s.mesh,
                                               s.options());
    ASSERT_TRUE(e.empty()) << e[0].message;
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"plant.mtl", "plant.obj"}));
    std::ifstream obj(dir.path / "plant.obj");
    size_t v = 0, vn = 0, vt = 0, f = 0, usemtl = 0;
    std::string line, mtllib;
    std::vector<std::string> firstFace;
    while (std::getline(obj, line)) {
        std::istringstream in(line);
        std::string tag;
        in >> tag;
        if (tag == "v") ++v;
        else if (tag == "vn") ++vn;
        else if (tag == "vt") ++vt;
        else if (tag == "usemtl") ++usemtl;
        else if (tag == "mtllib") in >> mtllib;
        else if (tag == "f") {
            if (f++ == 0)
                for (std::string c; in >> c;) firstFace.push_back(c);
        }
    }
    EXPECT_EQ(v, s.mesh.vertexCount());
    EXPECT_EQ(vn, s.mesh.vertexCount());
    EXPECT_EQ(vt, s.mesh.vertexCount());
    EXPECT_EQ(f, s.mesh.triangleCount());
    EXPECT_EQ(usemtl, 3u);
    EXPECT_EQ(mtllib, "plant.mtl");
    const uint32_t a = s.mesh.indices[0] + 1;
    ASSERT_EQ(firstFace.size(), 3u);
    EXPECT_EQ(firstFace[0], std::to_string(a) + "/" + std::to_string(a) + "/" + std::to_string(a));
    std::ifstream mtl(dir.path / "plant.mtl");
    std::stringstream all;
    all << mtl.rdbuf();
    EXPECT_NE(all.str().find("newmtl bark_1"), std::string::npos);
    EXPECT_NE(all.str().find("newmtl bark_2"), std::string::npos);
    EXPECT_NE(all.str().find("newmtl leaf_0"), std::string::npos);
}

TEST(GltfValidator, SampleFilesHaveNoErrorsAndNoWarnings) {
    TempDir dir("validator");
    Sample s;
    ASSERT_TRUE(writeGltf(dir.path / "plant.glb", s.plant, s.mesh, s.options()).empty());
    ASSERT_TRUE(writeGltf(dir.path / "plant.gltf", s.plant, s.mesh, s.options()).empty());
    // A plant without bones: an unskinned mesh.
    Plant bare;
    SkinnedMesh leaf = testing::leafMesh(0, 0, 0);
    ASSERT_TRUE(writeGltf(dir.path / "bare.glb", bare, leaf).empty());
    const std::string script = std::string(SYLVA_EXAMPLES_DIR) + "/../scripts/gltf-validate.sh";
    const std::string cmd = "bash '" + script + "' '" + (dir.path / "plant.glb").string() + "' '" +
                            (dir.path / "plant.gltf").string() + "' '" +
                            (dir.path / "bare.glb").string() + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << cmd;
    // A validator that cannot be installed is a failure, not a skip: scripts/setup.sh installs
    // node and npm, and a test that did not check anything must not count as passing.
    ASSERT_NE(WEXITSTATUS(status), 77) << "the glTF validator could not be installed: " << cmd;
    EXPECT_EQ(WEXITSTATUS(status), 0) << cmd;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream all;
    all << in.rdbuf();
    return all.str();
}

bool mentions(const std::vector<lsys::Diagnostic>& e, const std::string& part) {
    for (const lsys::Diagnostic& d : e)
        if (d.message.find(part) != std::string::npos) return true;
    return false;
}

TEST(UriReference, OnlyUnreservedCharactersStandForThemselves) {
    // RFC 3986 2.3 by hand: '#' is 0x23, '?' 0x3F, '%' 0x25, ' ' 0x20, ':' 0x3A; UTF-8 'a with
    // diaeresis' is C3 A4.
    EXPECT_EQ(uriReference("a#b?c%20d.bin"), "a%23b%3Fc%2520d.bin");
    EXPECT_EQ(uriReference("my plant.bin"), "my%20plant.bin");
    EXPECT_EQ(uriReference("c:x.bin"), "c%3Ax.bin");
    EXPECT_EQ(uriReference("\xC3\xA4.bin"), "%C3%A4.bin");
    EXPECT_EQ(uriReference("A-z_0.9~.bin"), "A-z_0.9~.bin");
}

TEST(GltfExport, AFileNameWithUriCharactersIsPercentEncodedAndValidates) {
    TempDir dir("uri");
    Sample s;
    const fs::path gltf = dir.path / "a#b?c%20d.gltf";
    ASSERT_TRUE(writeGltf(gltf, s.plant, s.mesh, s.options()).empty());
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"a#b?c%20d.bin", "a#b?c%20d.gltf"}));
    EXPECT_NE(slurp(gltf).find("\"uri\":\"a%23b%3Fc%2520d.bin\""), std::string::npos)
        << slurp(gltf);
    const std::string script = std::string(SYLVA_EXAMPLES_DIR) + "/../scripts/gltf-validate.sh";
    const std::string cmd = "bash '" + script + "' '" + gltf.string() + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << cmd;
    ASSERT_NE(WEXITSTATUS(status), 77) << "the glTF validator could not be installed: " << cmd;
    EXPECT_EQ(WEXITSTATUS(status), 0) << cmd;
}

TEST(ObjExport, ANameWithSpacesIsRefusedBeforeWriting) {
    TempDir dir("objspace");
    Sample s;
    const std::vector<lsys::Diagnostic> e = writeObj(dir.path / "my plant.obj", s.plant, s.mesh);
    EXPECT_TRUE(mentions(e, "mtllib")) << (e.empty() ? "" : e[0].message);
    EXPECT_TRUE(dir.files().empty());
}

TEST(OutputFiles, AReplacedFileKeepsItsModeAndAFailedOneLeavesNothing) {
    TempDir dir("mode");
    const fs::path f = dir.path / "a.txt";
    std::ofstream(f) << "old";
    ASSERT_EQ(::chmod(f.c_str(), 0640), 0);
    ASSERT_TRUE(writeFileAtomically(f, "new").empty());
    EXPECT_EQ(slurp(f), "new");
    struct stat st {};
    ASSERT_EQ(::stat(f.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 07777, 0640u);
    {
        // Created and dropped without a commit: the temporary goes with it.
        lsys::Result<OutputFile> pending = OutputFile::create(dir.path / "b.txt");
        ASSERT_TRUE(pending.ok());
        pending.value->write("partial");
        EXPECT_EQ(dir.files().size(), 2u);
    }
    EXPECT_EQ(dir.files(), std::vector<std::string>{"a.txt"});
}

TEST(OutputFiles, ASymbolicLinkIsFollowedAndStays) {
    TempDir dir("link");
    fs::create_directory(dir.path / "real");
    std::ofstream(dir.path / "real" / "plant.txt") << "old";
    fs::create_symlink("real/plant.txt", dir.path / "link.txt");
    ASSERT_TRUE(writeFileAtomically(dir.path / "link.txt", "new").empty());
    EXPECT_TRUE(fs::is_symlink(dir.path / "link.txt"));
    EXPECT_EQ(slurp(dir.path / "real" / "plant.txt"), "new");
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"link.txt", "real"}));
}

TEST(OutputFiles, DirectoriesSpecialFilesAndReadOnlyFilesAreRefused) {
    TempDir dir("refuse");
    fs::create_directory(dir.path / "dir.glb");
    EXPECT_TRUE(mentions(writeFileAtomically(dir.path / "dir.glb", "x"), "is a directory"));
    ASSERT_EQ(::mkfifo((dir.path / "fifo.glb").c_str(), 0644), 0);
    EXPECT_TRUE(
        mentions(writeFileAtomically(dir.path / "fifo.glb", "x"), "not a regular file"));
    EXPECT_TRUE(fs::is_fifo(dir.path / "fifo.glb"));
    // /dev/full is a character device (mknod c 1 7): never replaced, never written.
    EXPECT_TRUE(mentions(checkOutputTarget("/dev/full"), "not a regular file"));
    std::ofstream(dir.path / "ro.txt") << "keep";
    ASSERT_EQ(::chmod((dir.path / "ro.txt").c_str(), 0444), 0);
    EXPECT_TRUE(mentions(writeFileAtomically(dir.path / "ro.txt", "x"), "read-only (mode 0444)"));
    EXPECT_EQ(slurp(dir.path / "ro.txt"), "keep");
    EXPECT_TRUE(mentions(writeFileAtomically(dir.path / "no" / "a.txt", "x"), "does not exist"));
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"dir.glb", "fifo.glb", "ro.txt"}));
}

TEST(OutputFiles, TwoFilesAreCommittedAllOrNone) {
    TempDir dir("pair");
    std::ofstream(dir.path / "a.bin") << "old bin";
    std::ofstream(dir.path / "a.gltf") << "old gltf";
    lsys::Result<OutputFile> bin = OutputFile::create(dir.path / "a.bin");
    lsys::Result<OutputFile> gltf = OutputFile::create(dir.path / "a.gltf");
    ASSERT_TRUE(bin.ok() && gltf.ok());
    bin.value->write("new bin");
    gltf.value->write("new gltf");
    // The second target becomes a directory after the checks: its rename fails (EISDIR), so
    // the first, already renamed, must get its old contents back.
    fs::remove(dir.path / "a.gltf");
    fs::create_directory(dir.path / "a.gltf");
    std::ofstream(dir.path / "a.gltf" / "inside") << "x";
    OutputFile* files[] = {&*bin.value, &*gltf.value};
    const std::vector<lsys::Diagnostic> e = commitOutputFiles(files);
    EXPECT_TRUE(mentions(e, "cannot rename")) << (e.empty() ? "" : e[0].message);
    EXPECT_EQ(slurp(dir.path / "a.bin"), "old bin");
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"a.bin", "a.gltf"}));

    // With nothing in the way both are replaced.
    fs::remove_all(dir.path / "a.gltf");
    lsys::Result<OutputFile> bin2 = OutputFile::create(dir.path / "a.bin");
    lsys::Result<OutputFile> gltf2 = OutputFile::create(dir.path / "a.gltf");
    ASSERT_TRUE(bin2.ok() && gltf2.ok());
    bin2.value->write("new bin");
    gltf2.value->write("new gltf");
    OutputFile* files2[] = {&*bin2.value, &*gltf2.value};
    EXPECT_TRUE(commitOutputFiles(files2).empty());
    EXPECT_EQ(slurp(dir.path / "a.bin"), "new bin");
    EXPECT_EQ(slurp(dir.path / "a.gltf"), "new gltf");
    EXPECT_EQ(dir.files(), (std::vector<std::string>{"a.bin", "a.gltf"}));
}

}  // namespace
}  // namespace sylva::turtle
