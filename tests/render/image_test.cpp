// Image output: the tone curve and sRGB encoding, every format through OpenImageIO, errors
// that leave nothing behind, and the comparison used by the golden-image tests.

#include "render/image.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

namespace sylva::render {
namespace {

namespace fs = std::filesystem;

class ImageFiles : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("sylva_image_test_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    /// Files in the directory (a failed or finished write must leave no temporary).
    size_t fileCount() const {
        return static_cast<size_t>(std::distance(fs::directory_iterator(dir_), {}));
    }
    fs::path dir_;
};

Image gradient(int w, int h, const std::vector<std::string>& extra = {}) {
    Image img = makeImage(w, h, extra);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = img.at(x, y);
            const float a = (x + y) % 3 == 0 ? 0.5f : 1.0f;
            p[0] = a * 0.02f * x, p[1] = a * 0.05f * y, p[2] = a * 0.3f, p[3] = a;
            for (int c = 4; c < img.channelCount(); ++c) p[c] = float(c * 100 + x);
        }
    return img;
}

TEST(ImageEncoding, ToneCurveAndSrgbValues) {
    EXPECT_EQ(toneMap(0), 0.0f);
    EXPECT_NEAR(toneMap(1), 2.54f / 3.16f, 1e-6f);  // (2.51 + 0.03) / (2.43 + 0.59 + 0.14)
    EXPECT_EQ(toneMap(1e6f), 1.0f);                 // clamped (the curve tends to 2.51/2.43)
    EXPECT_NEAR(srgbEncode(0.5f), 0.735357f, 1e-5f);
    EXPECT_NEAR(srgbEncode(0.002f), 0.02584f, 1e-5f);  // the linear segment: 12.92 x
    EXPECT_NEAR(srgbEncode(1), 1.0f, 1e-6f);
}

TEST(ImageEncoding, FormatsByExtension) {
    EXPECT_EQ(*formatForPath("a.png").value, ImageFormat::Png);
    EXPECT_EQ(*formatForPath("a.JPG").value, ImageFormat::Jpeg);
    EXPECT_EQ(*formatForPath("a.tiff").value, ImageFormat::Tiff);
    EXPECT_EQ(*formatForPath("a.exr").value, ImageFormat::Exr);
    lsys::Result<ImageFormat> bad = formatForPath("a.xyz");
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.diagnostics[0].message.find(".xyz"), std::string::npos);
}

TEST_F(ImageFiles, PngHoldsTheDisplayBytesWithStraightAlpha) {
    const Image img = gradient(17, 9);
    ASSERT_TRUE(writeImage(dir_ / "a.png", img, {0.5f}).empty());
    EXPECT_EQ(fileCount(), 1u);
    lsys::Result<Image> back = readImage(dir_ / "a.png");
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back.value->width, 17);
    EXPECT_EQ(back.value->height, 9);
    ASSERT_EQ(back.value->channelCount(), 4);
    const std::vector<uint8_t> bytes = displayBytes(img, 0.5f);
    for (size_t i = 0; i < bytes.size(); ++i)
        ASSERT_EQ(std::lround(back.value->pixels[i] * 255), bytes[i]) << i;
    // Straight alpha: a half-covered pixel keeps the color of its fully covered neighbours'
    // formula, not a darkened one.
    const float* p = img.at(3, 0);  // (3 + 0) % 3 == 0: alpha 0.5, premultiplied R = 0.03
    EXPECT_EQ(bytes[(0 * 17 + 3) * 4 + 0],
              std::lround(srgbEncode(toneMap(p[0] / p[3] * std::exp2(0.5f))) * 255));
    EXPECT_EQ(bytes[(0 * 17 + 3) * 4 + 3], 128);
}

TEST_F(ImageFiles, ExrKeepsLinearValuesAndExtraChannels) {
    const Image img = gradient(8, 4, {"Z", "N.X", "N.Y", "N.Z", "boneId"});
    WriteOptions o;
    o.floatExr = true;
    ASSERT_TRUE(writeImage(dir_ / "a.exr", img, o).empty());
    lsys::Result<Image> back = readImage(dir_ / "a.exr");
    ASSERT_TRUE(back.ok());
    ASSERT_EQ(back.value->channelCount(), 9);
    for (const char* name : {"R", "G", "B", "A", "Z", "boneId"})
        EXPECT_NE(std::find(back.value->channels.begin(), back.value->channels.end(), name),
                  back.value->channels.end())
            << name;
    // OpenEXR may store channels in its own order; compare by name.
    for (int c = 0; c < 9; ++c) {
        const auto it = std::find(back.value->channels.begin(), back.value->channels.end(),
                                  img.channels[c]);
        const int bc = int(it - back.value->channels.begin());
        for (int i = 0; i < 32; ++i)
            ASSERT_EQ(back.value->pixels[i * 9 + bc], img.pixels[i * 9 + c]) << img.channels[c];
    }
    // Half floats: about three significant digits.
    ASSERT_TRUE(writeImage(dir_ / "h.exr", img).empty());
    lsys::Result<Image> half = readImage(dir_ / "h.exr");
    ASSERT_TRUE(half.ok());
    EXPECT_NEAR(half.value->at(7, 3)[0], img.at(7, 3)[0], 1e-3f);
}

TEST_F(ImageFiles, JpegAndTiffAreWritten) {
    const Image img = gradient(16, 16);
    ASSERT_TRUE(writeImage(dir_ / "a.jpg", img).empty());
    ASSERT_TRUE(writeImage(dir_ / "a.tif", img).empty());
    lsys::Result<Image> jpg = readImage(dir_ / "a.jpg");
    ASSERT_TRUE(jpg.ok());
    EXPECT_EQ(jpg.value->channelCount(), 3);  // JPEG has no alpha
    lsys::Result<Image> tif = readImage(dir_ / "a.tif");
    ASSERT_TRUE(tif.ok());
    EXPECT_EQ(tif.value->channelCount(), 4);
    EXPECT_EQ(fileCount(), 2u);
}

TEST_F(ImageFiles, ErrorsLeaveNothingBehind) {
    const Image img = gradient(4, 4);
    EXPECT_FALSE(writeImage(dir_ / "missing" / "a.png", img).empty());
    EXPECT_FALSE(checkWritable(dir_ / "missing" / "a.png").empty());
    EXPECT_FALSE(writeImage(dir_ / "a.bmpx", img).empty());
    EXPECT_FALSE(checkWritable(dir_).empty());  // a directory, and no image extension
    EXPECT_TRUE(checkWritable(dir_ / "fine.exr").empty());
    EXPECT_EQ(fileCount(), 0u);
    EXPECT_FALSE(readImage(dir_ / "none.png").ok());
}

TEST(ImageCompare, CountsPixelsOverTheLimit) {
    const Image a = gradient(10, 10);
    Image b = a;
    lsys::Result<ImageComparison> same = compareImages(a, b, 0.01f);
    ASSERT_TRUE(same.ok());
    EXPECT_EQ(same.value->meanError, 0.0);
    EXPECT_EQ(same.value->pixelsOver, 0u);
    b.at(2, 3)[1] += 0.5f;
    b.at(5, 5)[0] += 0.005f;
    lsys::Result<ImageComparison> diff = compareImages(a, b, 0.01f);
    ASSERT_TRUE(diff.ok());
    EXPECT_EQ(diff.value->pixelsOver, 1u);
    EXPECT_NEAR(diff.value->maxError, 0.5, 1e-6);
    EXPECT_NEAR(diff.value->meanError, 0.505 / 400, 1e-6);
    EXPECT_DOUBLE_EQ(diff.value->fractionOver, 0.01);
    const Image d = differenceImage(a, b, 2);
    EXPECT_NEAR(d.at(2, 3)[1], 1.0f, 1e-6f);
    EXPECT_EQ(d.at(2, 3)[3], 1.0f);
    EXPECT_FALSE(compareImages(a, gradient(10, 9), 0.01f).ok());
}

}  // namespace
}  // namespace sylva::render
