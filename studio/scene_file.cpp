// Scene files: TOML read with toml++ into SceneFile. Every table's keys are checked against
// the keys it may have; every value's type and range against what it may be; all errors of
// the file are collected, each at the line and column of the key or value at fault.

#include "studio/scene_file.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string_view>

#include "lsystem/source.h"
#include "turtle/subdivide.h"

namespace sylva::studio {

namespace {

namespace fs = std::filesystem;
using render::Vec3;

// Bounds of where things may stand, so that the renderer (Embree traces in float and asserts
// that ray origins stay within about 1.8e18) never sees a position it cannot handle, and a
// plant is not placed where float keeps no detail of it: a million metres from the origin
// (float still resolves 6 cm there), scales up to a million, angles up to 1e6 degrees.
constexpr double kMaxCoordinate = 1e6;
constexpr const char* kCoordinateRange = "from -1e6 to 1e6 (metres from the origin)";
constexpr double kMaxScale = 1e6;
constexpr const char* kScaleRange = "positive and at most 1e6";
constexpr double kMaxAngle = 1e6;
constexpr const char* kAngleRange = "from -1e6 to 1e6 degrees";

const char* typeName(toml::node_type t) {
    switch (t) {
        case toml::node_type::table:
            return "a table";
        case toml::node_type::array:
            return "an array";
        case toml::node_type::string:
            return "a string";
        case toml::node_type::integer:
            return "an integer";
        case toml::node_type::floating_point:
            return "a floating-point number";
        case toml::node_type::boolean:
            return "a boolean";
        case toml::node_type::date:
            return "a date";
        case toml::node_type::time:
            return "a time";
        case toml::node_type::date_time:
            return "a date-time";
        default:
            return "nothing";
    }
}


// Collects diagnostics and reads typed values, reporting at the value's position.
class Reader {
  public:
    Reader(std::string name, const std::string& text) : name_(std::move(name)) {
        std::istringstream in(text);
        for (std::string line; std::getline(in, line);) {
            if (!line.empty() && line.back() == '\r') line.pop_back();
            lines_.push_back(std::move(line));
        }
    }

    void error(const toml::source_region& where, std::string message) {
        lsys::Diagnostic d;
        d.file = name_;
        d.line = where.begin.line;
        d.col = where.begin.column;
        d.message = std::move(message);
        if (d.line >= 1 && d.line <= lines_.size()) d.lineText = lines_[d.line - 1];
        errors_.push_back(std::move(d));
    }
    std::vector<lsys::Diagnostic>& errors() { return errors_; }

    // Reports an unknown key of table `section`, with the nearest known key as a suggestion.
    void unknownKey(const toml::key& key, std::string_view section,
                    const std::vector<std::string_view>& known) {
        std::string message = fmt::format("unknown key '{}' in {}", key.str(), section);
        std::string_view best;
        size_t bestDistance = 3;
        for (std::string_view k : known) {
            const size_t d = lsys::editDistance(key.str(), k);
            if (d < bestDistance) best = k, bestDistance = d;
        }
        if (!best.empty()) {
            message += fmt::format("; did you mean '{}'?", best);
        } else {
            message += "; the keys are";
            const char* sep = " ";
            for (std::string_view k : known) message += fmt::format("{}'{}'", sep, k), sep = ", ";
        }
        error(key.source(), std::move(message));
    }

    void wrongType(const toml::node& n, std::string_view what, std::string_view expected) {
        error(n.source(), fmt::format("{} must be {}, not {}", what, expected, typeName(n.type())));
    }

    std::optional<double> number(const toml::node& n, std::string_view what) {
        if (auto v = n.as_floating_point()) {
            if (!std::isfinite(v->get())) {
                error(n.source(), fmt::format("{} must be a finite number", what));
                return std::nullopt;
            }
            return v->get();
        }
        if (auto v = n.as_integer()) return static_cast<double>(v->get());
        wrongType(n, what, "a number");
        return std::nullopt;
    }
    // A number stored as a float: checked in that type, so that 1e39 is an error rather than
    // an infinity after the conversion.
    std::optional<double> floatNumber(const toml::node& n, std::string_view what) {
        std::optional<double> v = number(n, what);
        if (v && std::abs(*v) > std::numeric_limits<float>::max()) {
            error(n.source(), fmt::format("{} must be a finite 32-bit float (at most {:g} in "
                                          "magnitude), not {:g}",
                                          what, std::numeric_limits<float>::max(), *v));
            return std::nullopt;
        }
        return v;
    }
    // A number in [lo, hi] (either bound may be infinite).
    std::optional<float> numberIn(const toml::node& n, std::string_view what, double lo, double hi,
                                  std::string_view range) {
        std::optional<double> v = number(n, what);
        if (!v) return std::nullopt;
        if (*v < lo || *v > hi) {
            error(n.source(), fmt::format("{} must be {}, not {}", what, range, *v));
            return std::nullopt;
        }
        if (!floatNumber(n, what)) return std::nullopt;
        return static_cast<float>(*v);
    }
    std::optional<int64_t> integer(const toml::node& n, std::string_view what, int64_t lo,
                                   int64_t hi) {
        auto v = n.as_integer();
        if (!v) {
            wrongType(n, what, "an integer");
            return std::nullopt;
        }
        if (v->get() < lo || v->get() > hi) {
            error(n.source(),
                  fmt::format("{} must be from {} to {}, not {}", what, lo, hi, v->get()));
            return std::nullopt;
        }
        return v->get();
    }
    std::optional<bool> boolean(const toml::node& n, std::string_view what) {
        if (auto v = n.as_boolean()) return v->get();
        wrongType(n, what, "true or false");
        return std::nullopt;
    }
    std::optional<std::string> string(const toml::node& n, std::string_view what) {
        if (auto v = n.as_string()) return v->get();
        wrongType(n, what, "a string");
        return std::nullopt;
    }
    // An array of three numbers, each in [lo, hi].
    std::optional<Vec3> vec3(const toml::node& n, std::string_view what, double lo = -HUGE_VAL,
                             double hi = HUGE_VAL, std::string_view range = "") {
        const toml::array* a = n.as_array();
        if (!a || a->size() != 3) {
            if (!a)
                wrongType(n, what, "an array of three numbers");
            else
                error(n.source(),
                      fmt::format("{} must be an array of three numbers, not {}", what, a->size()));
            return std::nullopt;
        }
        float c[3];
        bool ok = true;
        for (int i = 0; i < 3; ++i) {
            std::optional<float> v;
            if (range.empty()) {
                if (std::optional<double> d = floatNumber((*a)[i], what)) v = float(*d);
            } else {
                v = numberIn((*a)[i], what, lo, hi, range);
            }
            if (v)
                c[i] = *v;
            else
                ok = false;
        }
        if (!ok) return std::nullopt;
        return Vec3{c[0], c[1], c[2]};
    }
    const toml::table* table(const toml::node& n, std::string_view what) {
        if (const toml::table* t = n.as_table()) return t;
        wrongType(n, what, "a table");
        return nullptr;
    }

  private:
    std::string name_;
    std::vector<std::string> lines_;
    std::vector<lsys::Diagnostic> errors_;
};

// Assigns an optional value when it is set.
template <class T, class U>
void set(T& field, const std::optional<U>& value) {
    if (value) field = static_cast<T>(*value);
}

struct Parser {
    Parser(Reader& reader, fs::path dir) : r(reader), baseDir(std::move(dir)) {}
    Reader& r;
    fs::path baseDir;
    SceneFile scene;
    // Where things were given, for the checks across keys.
    std::optional<toml::source_region> viewAt, positionAt, targetAt, marginAt, heightAt, fovAt,
        projectionAt, upAt;
    std::vector<std::pair<std::string, toml::source_region>> instancePlantNames;

    void plant(const toml::table& t, ScenePlant& p, bool several) {
        static const std::vector<std::string_view> keys = {
            std::string_view("name"),       std::string_view("grammar"), std::string_view("steps"),
            std::string_view("seed"),       std::string_view("subdiv"),  std::string_view("sides"),
            std::string_view("width_scale")};
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "name") {
                set(p.name, r.string(v, "plant.name"));
            } else if (key == "grammar") {
                if (std::optional<std::string> g = r.string(v, "plant.grammar")) {
                    fs::path path = fs::path(*g).is_absolute() ? fs::path(*g) : baseDir / *g;
                    std::error_code ec;
                    if (g->empty()) {
                        r.error(v.source(),
                                "plant.grammar is empty (leave it out for the "
                                "built-in default tree)");
                    } else if (!fs::is_regular_file(path, ec)) {
                        r.error(v.source(), fmt::format("no such grammar file: {}",
                                                        path.lexically_normal().string()));
                    } else {
                        p.request.file = path.lexically_normal().string();
                    }
                }
            } else if (key == "steps") {
                set(p.request.steps, r.integer(v, "plant.steps", 0, 1'000'000'000));
            } else if (key == "seed") {
                set(p.request.seed, r.integer(v, "plant.seed", 0, INT64_MAX));
            } else if (key == "subdiv") {
                set(p.request.subdiv,
                    r.integer(v, "plant.subdiv", 0, turtle::kMaxSubdivisionLevel));
            } else if (key == "sides") {
                set(p.request.sides, r.integer(v, "plant.sides", 3, 64));
            } else if (key == "width_scale") {
                std::optional<double> s = r.number(v, "plant.width_scale");
                if (s && *s <= 0)
                    r.error(v.source(),
                            fmt::format("plant.width_scale must be positive, not {}", *s));
                else
                    set(p.request.widthScale, s);
            } else {
                r.unknownKey(k, "[plant]", keys);
            }
        }
        if (several && p.name.empty())
            r.error(t.source(), "each [[plant]] of a scene with several needs a name");
    }

    void camera(const toml::table& t) {
        static const std::vector<std::string_view> keys = {
            std::string_view("view"),     std::string_view("projection"),
            std::string_view("position"), std::string_view("target"),
            std::string_view("up"),       std::string_view("fov"),
            std::string_view("height"),   std::string_view("margin")};
        SceneCamera& c = scene.camera;
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "view") {
                viewAt = v.source();
                if (std::optional<std::string> s = r.string(v, "camera.view")) {
                    if (auto parsed = render::parseView(*s)) {
                        c.view = parsed->first;
                        c.projection = parsed->second;
                    } else {
                        r.error(v.source(),
                                fmt::format("unknown view '{}'; the views are front, side, top "
                                            "and three-quarter, each also with ortho- before it",
                                            *s));
                    }
                }
            } else if (key == "projection") {
                projectionAt = v.source();
                if (std::optional<std::string> s = r.string(v, "camera.projection")) {
                    if (*s == "perspective")
                        c.camera.projection = render::Camera::Projection::Perspective;
                    else if (*s == "orthographic")
                        c.camera.projection = render::Camera::Projection::Orthographic;
                    else
                        r.error(v.source(), fmt::format("camera.projection must be "
                                                        "\"perspective\" or \"orthographic\", "
                                                        "not \"{}\"",
                                                        *s));
                }
            } else if (key == "position") {
                positionAt = v.source();
                set(c.camera.position, r.vec3(v, "camera.position", -kMaxCoordinate,
                                              kMaxCoordinate, kCoordinateRange));
            } else if (key == "target") {
                targetAt = v.source();
                set(c.camera.target, r.vec3(v, "camera.target", -kMaxCoordinate, kMaxCoordinate,
                                            kCoordinateRange));
            } else if (key == "up") {
                upAt = v.source();
                set(c.camera.up, r.vec3(v, "camera.up"));
            } else if (key == "fov") {
                fovAt = v.source();
                set(c.camera.fovY, r.numberIn(v, "camera.fov", 1, 170, "from 1 to 170 degrees"));
            } else if (key == "height") {
                heightAt = v.source();
                set(c.camera.height, r.numberIn(v, "camera.height", 1e-6, 2 * kMaxCoordinate,
                                                        "positive and at most 2e6"));
            } else if (key == "margin") {
                marginAt = v.source();
                set(c.margin, r.numberIn(v, "camera.margin", 0, 0.45, "from 0 to 0.45"));
            } else {
                r.unknownKey(k, "[camera]", keys);
            }
        }
        using P = render::Camera::Projection;
        if (positionAt || targetAt) {
            c.explicitPlacement = true;
            const toml::source_region& at = positionAt ? *positionAt : *targetAt;
            if (viewAt)
                r.error(*viewAt,
                        "camera.view frames the scene by itself: leave it out when "
                        "the camera's position and target are given");
            if (!positionAt) r.error(at, "camera.target needs camera.position");
            if (!targetAt) r.error(at, "camera.position needs camera.target");
            if (marginAt)
                r.error(*marginAt,
                        "camera.margin is for a framed view (camera.view), not an "
                        "explicit camera");
            const Vec3 d{c.camera.target.x - c.camera.position.x,
                         c.camera.target.y - c.camera.position.y,
                         c.camera.target.z - c.camera.position.z};
            const double dl = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
            const Vec3 u = c.camera.up;
            const Vec3 x{d.y * u.z - d.z * u.y, d.z * u.x - d.x * u.z, d.x * u.y - d.y * u.x};
            const double xl = std::sqrt(x.x * x.x + x.y * x.y + x.z * x.z);
            if (positionAt && targetAt && dl == 0)
                r.error(*targetAt, "camera.target is the camera's position");
            else if (positionAt && targetAt &&
                     xl <= 1e-6 * dl * std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z))
                r.error(upAt ? *upAt : *targetAt,
                        "camera.up is parallel to the view direction (or zero)");
            if (c.camera.projection == P::Perspective && heightAt)
                r.error(*heightAt,
                        "camera.height is for an orthographic camera "
                        "(projection = \"orthographic\")");
            if (c.camera.projection == P::Orthographic && fovAt)
                r.error(*fovAt, "camera.fov is for a perspective camera");
        } else {
            for (auto [at, what] :
                 {std::pair{upAt, "camera.up"}, std::pair{heightAt, "camera.height"},
                  std::pair{projectionAt, "camera.projection"}}) {
                if (at)
                    r.error(*at, fmt::format("{} is for an explicit camera (with position and "
                                             "target); a framed view takes its projection "
                                             "from its name (\"ortho-front\")",
                                             what));
            }
            if (fovAt && c.projection == P::Orthographic)
                r.error(*fovAt, "camera.fov is for a perspective view, not an ortho- view");
        }
    }

    void sun(const toml::table& t) {
        static const std::vector<std::string_view> keys = {
            std::string_view("azimuth"), std::string_view("elevation"),
            std::string_view("angular_radius"), std::string_view("intensity"),
            std::string_view("color")};
        render::Sun& s = scene.environment.sun;
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "azimuth")
                set(s.azimuth, r.numberIn(v, "sun.azimuth", -360, 360, "from -360 to 360 degrees"));
            else if (key == "elevation")
                set(s.elevation, r.numberIn(v, "sun.elevation", -90, 90, "from -90 to 90 degrees"));
            else if (key == "angular_radius")
                set(s.angularRadius,
                    r.numberIn(v, "sun.angular_radius", 0, 45, "from 0 to 45 degrees"));
            else if (key == "intensity")
                set(s.intensity, r.numberIn(v, "sun.intensity", 0, HUGE_VAL, "zero or positive"));
            else if (key == "color")
                set(s.color, r.vec3(v, "sun.color", 0, HUGE_VAL, "zero or positive"));
            else
                r.unknownKey(k, "[sun]", keys);
        }
    }

    void sky(const toml::table& t) {
        static const std::vector<std::string_view> keys = {
            std::string_view("kind"), std::string_view("zenith"), std::string_view("horizon"),
            std::string_view("intensity")};
        render::Sky& s = scene.environment.sky;
        std::optional<toml::source_region> zenithAt;
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "kind") {
                if (std::optional<std::string> kind = r.string(v, "sky.kind")) {
                    if (*kind == "gradient")
                        s.kind = render::Sky::Kind::Gradient;
                    else if (*kind == "constant")
                        s.kind = render::Sky::Kind::Constant;
                    else
                        r.error(v.source(), fmt::format("sky.kind must be \"gradient\" or "
                                                        "\"constant\", not \"{}\"",
                                                        *kind));
                }
            } else if (key == "zenith") {
                zenithAt = v.source();
                set(s.zenith, r.vec3(v, "sky.zenith", 0, HUGE_VAL, "zero or positive"));
            } else if (key == "horizon") {
                set(s.horizon, r.vec3(v, "sky.horizon", 0, HUGE_VAL, "zero or positive"));
            } else if (key == "intensity") {
                set(s.intensity, r.numberIn(v, "sky.intensity", 0, HUGE_VAL, "zero or positive"));
            } else {
                r.unknownKey(k, "[sky]", keys);
            }
        }
        if (zenithAt && s.kind == render::Sky::Kind::Constant)
            r.error(*zenithAt,
                    "sky.zenith is not used by a constant sky (its radiance is "
                    "sky.horizon)");
    }

    void ground(const toml::table& t) {
        static const std::vector<std::string_view> keys = {
            std::string_view("enabled"), std::string_view("height"), std::string_view("color"),
            std::string_view("variation"), std::string_view("haze_distance")};
        render::Ground& g = scene.environment.ground;
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "enabled")
                set(g.enabled, r.boolean(v, "ground.enabled"));
            else if (key == "height")
                set(g.height, r.numberIn(v, "ground.height", -kMaxCoordinate, kMaxCoordinate,
                                         kCoordinateRange));
            else if (key == "color")
                set(g.color, r.vec3(v, "ground.color", 0, 1, "from 0 to 1 (an albedo)"));
            else if (key == "variation")
                set(g.variation, r.numberIn(v, "ground.variation", 0, 1, "from 0 to 1"));
            else if (key == "haze_distance")
                set(g.hazeDistance, r.floatNumber(v, "ground.haze_distance"));
            else
                r.unknownKey(k, "[ground]", keys);
        }
    }

    void renderTable(const toml::table& t) {
        static const std::vector<std::string_view> keys = {
            std::string_view("size"),   std::string_view("width"),   std::string_view("height"),
            std::string_view("spp"),    std::string_view("bounces"), std::string_view("exposure"),
            std::string_view("output"), std::string_view("threads"), std::string_view("aovs")};
        render::RenderSettings& s = scene.settings;
        std::optional<toml::source_region> sizeAt, sideAt;
        const int64_t maxSide = render::kMaxImageSide;
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "size") {
                sizeAt = v.source();
                const toml::array* a = v.as_array();
                if (!a || a->size() != 2) {
                    if (!a)
                        r.wrongType(v, "render.size", "an array [width, height]");
                    else
                        r.error(v.source(), fmt::format("render.size must be [width, height], "
                                                        "not {} values",
                                                        a->size()));
                } else {
                    set(s.width, r.integer((*a)[0], "render.size width", 1, maxSide));
                    set(s.height, r.integer((*a)[1], "render.size height", 1, maxSide));
                }
            } else if (key == "width") {
                sideAt = v.source();
                set(s.width, r.integer(v, "render.width", 1, maxSide));
            } else if (key == "height") {
                sideAt = v.source();
                set(s.height, r.integer(v, "render.height", 1, maxSide));
            } else if (key == "spp") {
                set(s.spp, r.integer(v, "render.spp", 1, 65536));
            } else if (key == "bounces") {
                set(s.bounces, r.integer(v, "render.bounces", 0, 1));
            } else if (key == "exposure") {
                set(scene.exposure,
                    r.numberIn(v, "render.exposure", -30, 30, "from -30 to 30 stops"));
            } else if (key == "output") {
                if (std::optional<std::string> o = r.string(v, "render.output")) {
                    const fs::path path = fs::path(*o).is_absolute() ? fs::path(*o) : baseDir / *o;
                    lsys::Result<render::ImageFormat> f = render::formatForPath(path);
                    if (o->empty())
                        r.error(v.source(), "render.output is empty");
                    else if (!f.ok())
                        for (const lsys::Diagnostic& d : f.diagnostics)
                            r.error(v.source(), fmt::format("render.output: {}", d.message));
                    else
                        scene.output = path.lexically_normal().string();
                }
            } else if (key == "threads") {
                set(s.threads, r.integer(v, "render.threads", 0, 4096));
            } else if (key == "aovs") {
                set(s.aovs, r.boolean(v, "render.aovs"));
            } else {
                r.unknownKey(k, "[render]", keys);
            }
        }
        if (sizeAt && sideAt)
            r.error(*sideAt,
                    "render.width and render.height repeat render.size: give one or "
                    "the other");
    }

    void materials(const toml::table& t) {
        static const std::vector<std::string_view> keys = {std::string_view("bark"),
                                                           std::string_view("leaf")};
        const render::Palette defaults = render::defaultPalette();
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key != "bark" && key != "leaf") {
                r.unknownKey(k, "[materials]", keys);
                continue;
            }
            const bool bark = key == "bark";
            const std::string what = fmt::format("materials.{}", key);
            const toml::array* a = v.as_array();
            if (!a) {
                r.wrongType(v, what, "an array of tables ({color = [r, g, b], ...})");
                continue;
            }
            if (a->empty()) {
                r.error(v.source(), fmt::format("{} is empty: give at least one material, or "
                                                "leave it out for the default ones",
                                                what));
                continue;
            }
            std::vector<render::Material> list;
            const std::vector<render::Material>& base = bark ? defaults.bark : defaults.leaf;
            for (size_t i = 0; i < a->size(); ++i) {
                const std::string item = fmt::format("{}[{}]", what, i);
                const toml::table* m = r.table((*a)[i], item);
                // Keys left out keep the default material of the same color index.
                render::Material mat = base.empty() ? render::Material{} : base[i % base.size()];
                if (m) material(*m, item, mat);
                list.push_back(mat);
            }
            (bark ? scene.palette.bark : scene.palette.leaf) = std::move(list);
        }
    }

    void material(const toml::table& t, const std::string& what, render::Material& m) {
        static const std::vector<std::string_view> keys = {
            std::string_view("color"), std::string_view("specular"), std::string_view("roughness"),
            std::string_view("translucency")};
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            const std::string name = fmt::format("{}.{}", what, key);
            if (key == "color")
                set(m.color, r.vec3(v, name, 0, 1, "from 0 to 1 (an albedo)"));
            else if (key == "specular")
                set(m.specular, r.numberIn(v, name, 0, 1, "from 0 to 1"));
            else if (key == "roughness")
                set(m.roughness, r.numberIn(v, name, 0, 1, "from 0 to 1"));
            else if (key == "translucency")
                set(m.translucency, r.numberIn(v, name, 0, 1, "from 0 to 1"));
            else
                r.unknownKey(k, fmt::format("{}", what), keys);
        }
    }

    void instance(const toml::table& t, size_t index) {
        static const std::vector<std::string_view> keys = {
            std::string_view("plant"), std::string_view("translation"),
            std::string_view("rotation"), std::string_view("scale")};
        const std::string what = fmt::format("instance[{}]", index);
        std::array<float, 3> translation{0, 0, 0}, rotation{0, 0, 0}, scale{1, 1, 1};
        std::optional<std::pair<std::string, toml::source_region>> plantName;
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            const std::string name = fmt::format("{}.{}", what, key);
            if (key == "plant") {
                if (std::optional<std::string> p = r.string(v, name))
                    plantName = std::pair{*p, v.source()};
            } else if (key == "translation") {
                if (std::optional<Vec3> p =
                        r.vec3(v, name, -kMaxCoordinate, kMaxCoordinate, kCoordinateRange))
                    translation = {p->x, p->y, p->z};
            } else if (key == "rotation") {
                if (std::optional<Vec3> p = r.vec3(v, name, -kMaxAngle, kMaxAngle, kAngleRange))
                    rotation = {p->x, p->y, p->z};
            } else if (key == "scale") {
                if (v.is_array()) {
                    if (std::optional<Vec3> p = r.vec3(v, name, 1e-9, kMaxScale, kScaleRange))
                        scale = {p->x, p->y, p->z};
                } else if (std::optional<float> s =
                               r.numberIn(v, name, 1e-9, kMaxScale, kScaleRange)) {
                    scale = {*s, *s, *s};
                }
            } else {
                r.unknownKey(k, "[[instance]]", keys);
            }
        }
        SceneInstance inst;
        inst.transform = instanceTransform(translation, rotation, scale);
        scene.instances.push_back(inst);
        instancePlantNames.emplace_back(plantName ? plantName->first : std::string(),
                                        plantName ? plantName->second : t.source());
    }

    // Instances name their plant; resolved once every [[plant]] is known.
    void resolveInstancePlants() {
        for (size_t i = 0; i < scene.instances.size(); ++i) {
            const auto& [name, at] = instancePlantNames[i];
            if (name.empty()) {
                if (scene.plants.size() > 1)
                    r.error(at, fmt::format("instance[{}] needs plant = \"name\": the scene has "
                                            "{} plants",
                                            i, scene.plants.size()));
                continue;
            }
            auto found = std::find_if(scene.plants.begin(), scene.plants.end(),
                                      [&](const ScenePlant& p) { return p.name == name; });
            if (found == scene.plants.end()) {
                std::string names;
                for (const ScenePlant& p : scene.plants)
                    if (!p.name.empty())
                        names += fmt::format("{}'{}'", names.empty() ? "" : ", ", p.name);
                r.error(at, fmt::format("instance[{}]: no plant is named '{}'{}", i, name,
                                        names.empty() ? " (name the plant with plant.name)"
                                                      : fmt::format("; the plants are {}", names)));
                continue;
            }
            scene.instances[i].plant = uint32_t(found - scene.plants.begin());
        }
    }

    void root(const toml::table& t) {
        static const std::vector<std::string_view> keys = {
            std::string_view("plant"),     std::string_view("camera"),  std::string_view("sun"),
            std::string_view("sky"),       std::string_view("ground"),  std::string_view("render"),
            std::string_view("materials"), std::string_view("instance")};
        for (auto&& [k, v] : t) {
            const std::string_view key = k.str();
            if (key == "plant") {
                if (const toml::array* a = v.as_array()) {
                    scene.plants.clear();
                    if (a->empty()) r.error(v.source(), "plant is an empty array");
                    for (size_t i = 0; i < a->size(); ++i) {
                        scene.plants.emplace_back();
                        if (const toml::table* p = r.table((*a)[i], fmt::format("plant[{}]", i)))
                            plant(*p, scene.plants.back(), a->size() > 1);
                    }
                    for (size_t i = 0; i < scene.plants.size(); ++i)
                        for (size_t j = 0; j < i; ++j)
                            if (!scene.plants[i].name.empty() &&
                                scene.plants[i].name == scene.plants[j].name)
                                r.error((*a)[i].source(), fmt::format("two plants are named '{}'",
                                                                      scene.plants[i].name));
                    if (scene.plants.empty()) scene.plants.emplace_back();
                } else if (const toml::table* p = r.table(v, "[plant]")) {
                    plant(*p, scene.plants.front(), false);
                }
            } else if (key == "camera") {
                if (const toml::table* c = r.table(v, "[camera]")) camera(*c);
            } else if (key == "sun") {
                if (const toml::table* c = r.table(v, "[sun]")) sun(*c);
            } else if (key == "sky") {
                if (const toml::table* c = r.table(v, "[sky]")) sky(*c);
            } else if (key == "ground") {
                if (const toml::table* c = r.table(v, "[ground]")) ground(*c);
            } else if (key == "render") {
                if (const toml::table* c = r.table(v, "[render]")) renderTable(*c);
            } else if (key == "materials") {
                if (const toml::table* c = r.table(v, "[materials]")) materials(*c);
            } else if (key == "instance") {
                const toml::array* a = v.as_array();
                if (!a) {
                    r.wrongType(v, "instance", "an array of tables ([[instance]])");
                    continue;
                }
                for (size_t i = 0; i < a->size(); ++i)
                    if (const toml::table* p = r.table((*a)[i], fmt::format("instance[{}]", i)))
                        instance(*p, i);
            } else {
                r.unknownKey(k, "the scene file", keys);
            }
        }
        resolveInstancePlants();
    }
};

}  // namespace

render::Transform instanceTransform(const std::array<float, 3>& translation,
                                    const std::array<float, 3>& rotationDegrees,
                                    const std::array<float, 3>& scale) {
    // R = Rz Ry Rx (X first); M = T R S. Column-major: m[4c + r].
    const double k = M_PI / 180;
    const double cx = std::cos(rotationDegrees[0] * k), sx = std::sin(rotationDegrees[0] * k);
    const double cy = std::cos(rotationDegrees[1] * k), sy = std::sin(rotationDegrees[1] * k);
    const double cz = std::cos(rotationDegrees[2] * k), sz = std::sin(rotationDegrees[2] * k);
    const double R[3][3] = {
        {cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz},
        {cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz},
        {-sy, sx * cy, cx * cy},
    };
    render::Transform t;
    for (int c = 0; c < 3; ++c)
        for (int row = 0; row < 3; ++row)
            t.m[4 * c + row] = static_cast<float>(R[row][c] * scale[c]);
    t.m[12] = translation[0];
    t.m[13] = translation[1];
    t.m[14] = translation[2];
    t.m[3] = t.m[7] = t.m[11] = 0;
    t.m[15] = 1;
    return t;
}

lsys::Result<SceneFile> parseScene(const std::string& text, const std::string& name,
                                   const std::filesystem::path& baseDir) {
    Reader reader(name, text);
    toml::table table;
    try {
        table = toml::parse(text, name);
    } catch (const toml::parse_error& e) {
        reader.error(e.source(), std::string(e.description()));
        return {std::nullopt, std::move(reader.errors())};
    }
    Parser parser(reader, baseDir);
    parser.root(table);
    if (!reader.errors().empty()) {
        // toml++ keeps a table's keys sorted by name; report in the order of the file.
        std::stable_sort(reader.errors().begin(), reader.errors().end(),
                         [](const lsys::Diagnostic& a, const lsys::Diagnostic& b) {
                             return std::pair(a.line, a.col) < std::pair(b.line, b.col);
                         });
        return {std::nullopt, std::move(reader.errors())};
    }
    return {std::move(parser.scene), {}};
}

lsys::Result<SceneFile> readSceneFile(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::error_code ec;
    if (!in || !fs::is_regular_file(path, ec))
        return {std::nullopt, {lsys::Diagnostic{path.string(), 0, 0, "no such scene file", ""}}};
    std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    fs::path dir = path.parent_path();
    if (dir.empty()) dir = ".";
    return parseScene(text, path.string(), dir);
}

}  // namespace sylva::studio
