// Text and JSON output: the module syntax, shortest round-trip numbers, spaces after
// multi-character names where the next module would be misread, text that reads back as the
// same modules, and JSON with escaping.
//
// Number checks: a few exact strings worked by hand, then properties checked against the C
// library independently of the implementation (strtod reads the text back to the same bits,
// and printf with one significant digit fewer does not).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/grammar.h"
#include "lsystem/lstring.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"

namespace sylva::lsys {
namespace {

std::string diagnosticsText(const std::vector<Diagnostic>& diagnostics) {
    std::string out;
    for (const Diagnostic& d : diagnostics) out += formatDiagnostic(d) + "\n";
    return out;
}

struct Parsed {
    Grammar grammar;
    LString string;
};

/// Parses `text` and derives `steps` steps.
bool deriveText(const std::string& text, int steps, Parsed& out) {
    Result<Grammar> g = parseGrammarString(text);
    if (!g.ok()) {
        ADD_FAILURE() << "parse failed for:\n" << text << "\n" << diagnosticsText(g.diagnostics);
        return false;
    }
    out.grammar = std::move(*g.value);
    DeriveOptions o;
    o.steps = steps;
    o.seed = 17;
    Result<LString> s = derive(out.grammar, o);
    if (!s.ok()) {
        ADD_FAILURE() << "derive failed for:\n" << text << "\n" << diagnosticsText(s.diagnostics);
        return false;
    }
    out.string = std::move(*s.value);
    return true;
}

std::string axiomText(const std::string& grammar) {
    Parsed p;
    if (!deriveText(grammar, 0, p)) return "error";
    return toText(p.string, p.grammar);
}

std::string axiomJson(const std::string& grammar) {
    Parsed p;
    if (!deriveText(grammar, 0, p)) return "error";
    return toJson(p.string, p.grammar);
}

/// Names and parameter bits of every module: comparable across grammars whose symbol ids
/// differ.
struct NamedModule {
    std::string name;
    std::vector<uint64_t> bits;
    bool operator==(const NamedModule& o) const { return name == o.name && bits == o.bits; }
};

std::ostream& operator<<(std::ostream& os, const NamedModule& m) {
    os << m.name << "(";
    for (uint64_t b : m.bits) {
        double d;
        std::memcpy(&d, &b, sizeof d);
        os << d << " ";
    }
    return os << ")";
}

std::vector<NamedModule> named(const LString& s, const Grammar& g) {
    std::vector<NamedModule> out;
    for (size_t i = 0; i < s.size(); ++i) {
        NamedModule m{g.symbols.at(s.sym[i]), {}};
        for (double v : s.paramsOf(i)) {
            uint64_t b;
            std::memcpy(&b, &v, sizeof b);
            m.bits.push_back(b);
        }
        out.push_back(std::move(m));
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Text format
// ---------------------------------------------------------------------------------------------

TEST(TextFormat, ModulesParametersAndBrackets) {
    EXPECT_EQ(axiomText("axiom: A(1,0.5)B[+(25.7)F(1.5)]\n"), "A(1,0.5)B[+(25.7)F(1.5)]");
    // Whitespace in the input is not kept; parameters are written without spaces.
    EXPECT_EQ(axiomText("axiom: A( 1 , 2 )  B [ - F ]\n"), "A(1,2)B[-F]");
}

TEST(TextFormat, DerivedParameters) {
    // One step of A(x) -> A(x/2)F(x*3) from A(1): A(0.5)F(3).
    Parsed p;
    ASSERT_TRUE(deriveText("axiom: A(1)\nA(x) --> A(x/2)F(x*3)\n", 1, p));
    EXPECT_EQ(toText(p.string, p.grammar), "A(0.5)F(3)");
}

TEST(TextFormat, ShortestRoundTripNumbers) {
    EXPECT_EQ(formatNumber(0.1), "0.1");
    EXPECT_EQ(formatNumber(0.5), "0.5");
    EXPECT_EQ(formatNumber(25.7), "25.7");
    EXPECT_EQ(formatNumber(1), "1");
    EXPECT_EQ(formatNumber(100), "100");
    EXPECT_EQ(formatNumber(-2.5), "-2.5");
    EXPECT_EQ(formatNumber(1e21), "1e+21");
    EXPECT_EQ(formatNumber(1.0 / 3.0), "0.3333333333333333");
    EXPECT_EQ(formatNumber(2.0 / 3.0), "0.6666666666666666");
    EXPECT_EQ(formatNumber(0.1 + 0.2), "0.30000000000000004");
    EXPECT_EQ(formatNumber(-0.0), "0");
    EXPECT_EQ(formatNumber(0.0), "0");
    EXPECT_EQ(formatNumber(123456789), "123456789");
    EXPECT_EQ(formatNumber(1e-7), "1e-07");
}

TEST(TextFormat, NegativeZeroInAString) {
    EXPECT_EQ(axiomText("axiom: A(-0)\n"), "A(0)");
    Parsed p;
    ASSERT_TRUE(deriveText("axiom: A(0)\nA(x) --> A(-x)\n", 1, p));
    EXPECT_EQ(toText(p.string, p.grammar), "A(0)");
}

TEST(TextFormat, LargeAndSmallNumbersInAString) {
    EXPECT_EQ(axiomText("axiom: A(1e21, 1/3, 0.1)\n"), "A(1e+21,0.3333333333333333,0.1)");
}

/// Reference for the shortest text that reads back to `v`, built from printf alone: the
/// fewest significant digits in %e form, the fewest decimals in %f form, and the shorter of
/// the two (%f on a tie), which is what "shortest round trip" means for std::to_chars too.
std::string referenceShortest(double v) {
    if (v == 0) return "0";
    char buf[512];
    std::string sci;
    for (int p = 0; p <= 17; ++p) {
        std::snprintf(buf, sizeof buf, "%.*e", p, v);
        if (std::strtod(buf, nullptr) == v) {
            sci = buf;
            break;
        }
    }
    std::string fix;
    if (std::fabs(v) >= 1e-7 && std::fabs(v) < 1e25) {
        for (int q = 0; q <= 32; ++q) {
            std::snprintf(buf, sizeof buf, "%.*f", q, v);
            if (std::strtod(buf, nullptr) == v) {
                fix = buf;
                break;
            }
        }
    }
    if (!fix.empty() && fix.size() <= sci.size()) return fix;
    return sci;
}

TEST(TextFormat, NumbersReadBackExactlyAndAreShortest) {
    std::mt19937_64 rng(12345);
    int checked = 0;
    for (int k = 0; k < 20000; ++k) {
        uint64_t bits = rng();
        double v;
        std::memcpy(&v, &bits, sizeof v);
        if (k % 4 == 1) v = std::ldexp(static_cast<double>(bits >> 11), -53) * 1000.0 - 500.0;
        if (k % 4 == 2) v = std::round(std::ldexp(static_cast<double>(bits >> 11), -53) * 1e6) / 1e3;
        if (k % 4 == 3) v = std::ldexp(static_cast<double>(bits >> 11), static_cast<int>(bits % 140) - 120);
        if (!std::isfinite(v)) continue;
        std::string s = formatNumber(v);
        double back = std::strtod(s.c_str(), nullptr);
        uint64_t backBits;
        std::memcpy(&backBits, &back, sizeof backBits);
        uint64_t vBits;
        double vz = v == 0 ? 0.0 : v;
        std::memcpy(&vBits, &vz, sizeof vBits);
        ASSERT_EQ(backBits, vBits) << s;
        ASSERT_EQ(s, referenceShortest(v));
        ++checked;
    }
    EXPECT_GT(checked, 19000);
}

// ---------------------------------------------------------------------------------------------
// Multi-character names
// ---------------------------------------------------------------------------------------------

TEST(TextNames, SpaceWhereTheNextModuleWouldMisread) {
    // With Ab declared, A followed by b must be written "A b" ("Ab" reads as one module).
    EXPECT_EQ(axiomText("module: Ab\naxiom: A b\n"), "A b");
    // Ab followed by b: "Abb" reads back as Ab, b.
    EXPECT_EQ(axiomText("module: Ab\naxiom: Ab b\n"), "Abb");
    // Parameters close the name: no space needed.
    EXPECT_EQ(axiomText("module: Ab\naxiom: A(1) b\n"), "A(1)b");
    // A followed by anything else.
    EXPECT_EQ(axiomText("module: Ab\naxiom: A c A\n"), "AcA");
    EXPECT_EQ(axiomText("module: Ab\naxiom: Ab Ab\n"), "AbAb");
}

TEST(TextNames, LongerDeclaredNames) {
    // Declared Ab and Abc: Ab followed by c would read as Abc.
    EXPECT_EQ(axiomText("module: Ab Abc\naxiom: Ab c Abc A b\n"), "Ab cAbcA b");
}

TEST(TextNames, MisreadSpanningThreeModules) {
    // With only Abc declared, the modules A, b, c written as "Abc" read back as the single
    // module Abc: a space is needed although neither "Ab" nor "bc" is a name. The check must
    // look past the next module.
    for (const char* grammar : {"module: Abc\naxiom: A b c\n", "module: Ab Abcd\naxiom: Ab c d\n"}) {
        Parsed p;
        ASSERT_TRUE(deriveText(grammar, 0, p));
        std::string text = toText(p.string, p.grammar);
        std::string decl(grammar, std::string(grammar).find("axiom:"));
        Parsed back;
        ASSERT_TRUE(deriveText(decl + "axiom: " + text + "\n", 0, back));
        EXPECT_EQ(named(back.string, back.grammar), named(p.string, p.grammar))
            << "written as '" << text << "'";
    }
}

TEST(TextNames, PredefinedAtModules) {
    // @Di and @Dd exist, so @D followed by i or d needs a space; @D followed by F does not.
    EXPECT_EQ(axiomText("axiom: @D i\n"), "@D i");
    EXPECT_EQ(axiomText("axiom: @D d\n"), "@D d");
    EXPECT_EQ(axiomText("axiom: @D F\n"), "@DF");
    EXPECT_EQ(axiomText("axiom: @Di F\n"), "@DiF");
    EXPECT_EQ(axiomText("axiom: @D(2) i\n"), "@D(2)i");
    // @G alone is not a module, so @Gs and @Ge are never split.
    EXPECT_EQ(axiomText("axiom: @Gs @Ge\n"), "@Gs@Ge");
}

TEST(TextNames, RoundTripThroughTheParser) {
    // A string with declared names, @-modules, random parameters of every magnitude and
    // negative values, written as text and parsed back as an axiom.
    const std::string decl = "module: Ab Abc\n";
    const std::string grammar = decl +
                                "axiom: A(1)b Ab c @D i Abc A b\n"
                                "A(x) --> A(x*ran(3)-1)[b(nran(0,1e-5))Ab]@D i Abc "
                                "F(1e21*ran(1), 1e-300*ran(1), -ran(1)) A b A(x/3)\n"
                                "b --> Ab c b\n";
    Parsed p;
    ASSERT_TRUE(deriveText(grammar, 3, p));
    ASSERT_GT(p.string.size(), 50u);
    std::string text = toText(p.string, p.grammar);
    Parsed back;
    ASSERT_TRUE(deriveText(decl + "axiom: " + text + "\n", 0, back)) << text;
    EXPECT_EQ(named(back.string, back.grammar), named(p.string, p.grammar)) << text;
    // And writing it again gives the same text.
    EXPECT_EQ(toText(back.string, back.grammar), text);
}

TEST(TextNames, RoundTripOfABracketedPlant) {
    Parsed p;
    ASSERT_TRUE(deriveText("axiom: F\nF --> F[+F]F[-F]F\n", 3, p));
    std::string text = toText(p.string, p.grammar);
    Parsed back;
    ASSERT_TRUE(deriveText("axiom: " + text + "\n", 0, back));
    EXPECT_EQ(named(back.string, back.grammar), named(p.string, p.grammar));
}

TEST(TextFormat, AppendTextRange) {
    Parsed p;
    ASSERT_TRUE(deriveText("axiom: A(1)B(2)C(3)D\n", 0, p));
    std::string out = "x";
    appendText(out, p.string, 1, 3, p.grammar);
    EXPECT_EQ(out, "xB(2)C(3)");
}

// ---------------------------------------------------------------------------------------------
// JSON
// ---------------------------------------------------------------------------------------------

TEST(TextJson, ExactOutput) {
    EXPECT_EQ(axiomJson("axiom: A(1,0.5)B\n"),
              R"([{"sym":"A","params":[1,0.5]},{"sym":"B","params":[]}])");
    EXPECT_EQ(axiomJson("axiom: [+(25.7)F(1e21)]\n"),
              R"([{"sym":"[","params":[]},{"sym":"+","params":[25.7]},)"
              R"({"sym":"F","params":[1e+21]},{"sym":"]","params":[]}])");
}

TEST(TextJson, EscapesQuoteAndBackslash) {
    // \ is the roll module, " a plain one-character symbol.
    EXPECT_EQ(axiomJson("axiom: \\(30)A\"B\n"),
              R"([{"sym":"\\","params":[30]},{"sym":"A","params":[]},)"
              R"({"sym":"\"","params":[]},{"sym":"B","params":[]}])");
}

TEST(TextJson, MultiCharacterNames) {
    EXPECT_EQ(axiomJson("module: Ab\naxiom: Ab(2) @Di\n"),
              R"([{"sym":"Ab","params":[2]},{"sym":"@Di","params":[]}])");
}

TEST(TextJson, EmptyString) {
    Parsed p;
    ASSERT_TRUE(deriveText("axiom: A\nA --> *\n", 1, p));
    EXPECT_EQ(toJson(p.string, p.grammar), "[]");
    EXPECT_EQ(toText(p.string, p.grammar), "");
}

TEST(TextJson, AppendJsonRange) {
    Parsed p;
    ASSERT_TRUE(deriveText("axiom: A(1)B(2)C\n", 0, p));
    std::string out;
    appendJson(out, p.string, 1, 3, p.grammar);
    EXPECT_EQ(out, R"({"sym":"B","params":[2]},{"sym":"C","params":[]})");
}

}  // namespace
}  // namespace sylva::lsys
