// Golden images: small renders of example grammars by the `sylva` program, compared with the
// references in tests/render/golden/ by OpenImageIO's ImageBufAlgo::compare.
//
// The references were made by this renderer and looked at; the analytic tests in
// render_test.cpp are the independent check of its numbers. These catch unintended changes in
// what users see. A failing case writes the new render and a difference image (errors x4)
// into the test's working directory and names them. After an intended change regenerate the
// references with scripts/update-golden.sh, look at them, and commit them.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "render/image.h"
#include "tests/studio/process.h"

namespace sylva::render {
namespace {

namespace fs = std::filesystem;

struct GoldenCase {
    const char* name;      ///< reference file stem
    const char* grammar;   ///< relative to examples/, or "" for the built-in default plant
    std::vector<std::string> options;
};

/// gtest prints a case by its name.
void PrintTo(const GoldenCase& c, std::ostream* os) { *os << c.name; }

/// Thresholds on 8-bit display values in 0..1: the same machine reproduces references
/// exactly; another CPU may take other Embree code paths (AVX2 vs AVX-512), which moves a few
/// edge pixels.
constexpr float kPixelLimit = 0.1f;     ///< a value differing by more counts its pixel as over
constexpr double kMaxMeanError = 0.004; ///< mean absolute difference over all values
constexpr double kMaxFractionOver = 0.01;  ///< at most 1% of the pixels over the limit

const GoldenCase kCases[] = {
    {"fig1_24a", "abop/fig1_24a.lsys", {"-n", "4"}},
    {"fig2_6a_front", "abop/fig2_6a.lsys", {"-n", "10", "--camera", "ortho-front"}},
    {"fig2_8", "abop/fig2_8.lsys", {"-n", "6", "--sun", "60,35"}},
    {"fig1_24c_no_ground", "abop/fig1_24c.lsys", {"-n", "4", "--no-ground"}},
    {"default_tree", "", {}},
};

class Golden : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(Golden, MatchesReference) {
    const GoldenCase& c = GetParam();
    const fs::path outDir = fs::current_path() / "golden-out";
    fs::create_directories(outDir);
    const fs::path rendered = outDir / (std::string(c.name) + ".png");
    const fs::path reference = fs::path(SYLVA_SOURCE_DIR) / "tests/render/golden" /
                               (std::string(c.name) + ".png");
    std::vector<std::string> args = {"render"};
    if (*c.grammar) args.push_back(std::string(SYLVA_EXAMPLES_DIR) + "/" + c.grammar);
    args.insert(args.end(), {"-o", rendered.string(), "--size", "128x128", "--spp", "4",
                             "--threads", "2", "--quiet"});
    args.insert(args.end(), c.options.begin(), c.options.end());
    const testing::RunResult r = testing::run(SYLVA_BIN, args);
    ASSERT_EQ(r.exitCode, 0) << r.err;

    if (std::getenv("SYLVA_UPDATE_GOLDEN")) {
        fs::copy_file(rendered, reference, fs::copy_options::overwrite_existing);
        FAIL() << "updated " << reference << " (SYLVA_UPDATE_GOLDEN is set: look at it, "
               << "commit it, and run again without it)";
    }
    lsys::Result<Image> got = readImage(rendered);
    ASSERT_TRUE(got.ok()) << got.diagnostics[0].message;
    lsys::Result<Image> want = readImage(reference);
    ASSERT_TRUE(want.ok()) << "no reference " << reference
                           << " (scripts/update-golden.sh makes it)";
    lsys::Result<ImageComparison> cmp = compareImages(*got.value, *want.value, kPixelLimit);
    ASSERT_TRUE(cmp.ok()) << cmp.diagnostics[0].message;
    const bool pass =
        cmp.value->meanError <= kMaxMeanError && cmp.value->fractionOver <= kMaxFractionOver;
    if (!pass) {
        const fs::path diff = outDir / (std::string(c.name) + ".diff.png");
        writeImage(diff, differenceImage(*got.value, *want.value, 4));
        ADD_FAILURE() << c.name << ": mean error " << cmp.value->meanError << " (limit "
                      << kMaxMeanError << "), " << cmp.value->pixelsOver << " pixels over "
                      << kPixelLimit << " (" << 100 * cmp.value->fractionOver << "%, limit "
                      << 100 * kMaxFractionOver << "%); rendered: " << rendered
                      << ", difference: " << diff;
    }
}

INSTANTIATE_TEST_SUITE_P(Examples, Golden, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<GoldenCase>& i) {
                             return std::string(i.param.name);
                         });

TEST(GoldenDeterminism, SameBytesAtOneAndTwoThreads) {
    const fs::path outDir = fs::current_path() / "golden-out";
    fs::create_directories(outDir);
    std::vector<std::vector<float>> pixels;
    for (const char* threads : {"1", "2"}) {
        const fs::path out = outDir / (std::string("threads") + threads + ".exr");
        const testing::RunResult r = testing::run(
            SYLVA_BIN, {"render", std::string(SYLVA_EXAMPLES_DIR) + "/abop/fig2_8.lsys", "-n",
                        "5", "-o", out.string(), "--size", "96x64", "--spp", "3", "--threads",
                        threads, "--quiet", "--aovs"});
        ASSERT_EQ(r.exitCode, 0) << r.err;
        lsys::Result<Image> img = readImage(out);
        ASSERT_TRUE(img.ok());
        pixels.push_back(img.value->pixels);
    }
    EXPECT_TRUE(pixels[0] == pixels[1]);
}

}  // namespace
}  // namespace sylva::render
