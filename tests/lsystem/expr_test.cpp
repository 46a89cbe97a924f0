// Expression tests: precedence, associativity, every built-in function, random functions,
// statement blocks, global variables and #define macros, all evaluated through grammars.
//
// Each expression is checked twice where it can be: as an axiom parameter (constant, possibly
// folded at parse time) and in a successor that uses a formal parameter (compiled bytecode run
// during the derivation). Expected values are worked by hand or computed with <cmath> in the
// test (angles converted from degrees here, not by the library).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "lsystem/derive.h"
#include "lsystem/grammar.h"
#include "lsystem/lstring.h"
#include "lsystem/parse.h"

namespace sylva::lsys {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

std::string diagnosticsText(const std::vector<Diagnostic>& diagnostics) {
    std::string out;
    for (const Diagnostic& d : diagnostics) out += formatDiagnostic(d) + "\n";
    return out;
}

/// Module (name, parameters) of a derived string, for comparisons independent of symbol ids.
struct Mod {
    std::string name;
    std::vector<double> params;
    bool operator==(const Mod& o) const { return name == o.name && params == o.params; }
};

std::ostream& operator<<(std::ostream& os, const Mod& m) {
    os << m.name;
    if (!m.params.empty()) {
        os << "(";
        for (size_t i = 0; i < m.params.size(); ++i) os << (i ? "," : "") << m.params[i];
        os << ")";
    }
    return os;
}

std::vector<Mod> modulesOf(const LString& s, const Grammar& g) {
    std::vector<Mod> out;
    for (size_t i = 0; i < s.size(); ++i) {
        auto p = s.paramsOf(i);
        out.push_back({g.symbols.at(s.sym[i]), std::vector<double>(p.begin(), p.end())});
    }
    return out;
}

/// Parses `text` and derives `steps` steps; the modules, or an empty vector with a test
/// failure that shows the diagnostics.
std::vector<Mod> run(const std::string& text, int steps, uint64_t seed = 1) {
    Result<Grammar> g = parseGrammarString(text);
    if (!g.ok()) {
        ADD_FAILURE() << "parse failed for:\n" << text << "\n" << diagnosticsText(g.diagnostics);
        return {};
    }
    DeriveOptions o;
    o.steps = steps;
    o.seed = seed;
    Result<LString> s = derive(*g.value, o);
    if (!s.ok()) {
        ADD_FAILURE() << "derive failed for:\n" << text << "\n" << diagnosticsText(s.diagnostics);
        return {};
    }
    return modulesOf(*s.value, *g.value);
}

/// The single parameter of the first module after `steps` steps (NaN on any failure).
double firstParam(const std::string& text, int steps) {
    std::vector<Mod> m = run(text, steps);
    if (m.empty() || m[0].params.size() != 1) {
        ADD_FAILURE() << "expected a first module with one parameter from:\n" << text;
        return kNaN;
    }
    return m[0].params[0];
}

/// `expr` as an axiom parameter: `axiom: A(expr)`, no steps.
double axiomValue(const std::string& expr) { return firstParam("axiom: A(" + expr + ")\n", 0); }

/// `expr` in a successor with the formal parameter x bound to `x`: one step of
/// `A(x) --> B(expr)` from `axiom: A(x)`.
double succValue(const std::string& expr, double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return firstParam(std::string("axiom: A(") + buf + ")\nA(x) --> B(" + expr + ")\n", 1);
}

double deg(double d) { return d * kPi / 180.0; }

// ---------------------------------------------------------------------------------------------
// Precedence and associativity
// ---------------------------------------------------------------------------------------------

TEST(ExprPrecedence, PowerBindsTighterThanUnaryMinusOnItsLeft) {
    EXPECT_EQ(axiomValue("-2^2"), -4.0);
    EXPECT_EQ(succValue("-x^2", 2), -4.0);
    EXPECT_EQ(axiomValue("(-2)^2"), 4.0);
    EXPECT_EQ(succValue("(-x)^2", 2), 4.0);
}

TEST(ExprPrecedence, PowerAcceptsUnaryMinusOnItsRight) {
    EXPECT_EQ(axiomValue("2^-1"), 0.5);
    EXPECT_EQ(succValue("x^-1", 2), 0.5);
    EXPECT_EQ(succValue("2^-x", 2), 0.25);
}

TEST(ExprPrecedence, PowerIsRightAssociative) {
    EXPECT_EQ(axiomValue("2^3^2"), 512.0);
    EXPECT_EQ(succValue("x^3^2", 2), 512.0);
    EXPECT_EQ(axiomValue("(2^3)^2"), 64.0);
    EXPECT_EQ(succValue("2*x^2", 3), 18.0);  // ^ above *
}

TEST(ExprPrecedence, MultiplicationBeforeAddition) {
    EXPECT_EQ(axiomValue("1+2*3"), 7.0);
    EXPECT_EQ(succValue("1+x*3", 2), 7.0);
    EXPECT_EQ(axiomValue("(1+2)*3"), 9.0);
    EXPECT_EQ(succValue("(1+x)*3", 2), 9.0);
    EXPECT_EQ(succValue("x*3+1", 2), 7.0);
}

TEST(ExprPrecedence, LeftAssociativeArithmetic) {
    EXPECT_EQ(axiomValue("10-4-3"), 3.0);
    EXPECT_EQ(succValue("x-4-3", 10), 3.0);
    EXPECT_EQ(axiomValue("8/4/2"), 1.0);
    EXPECT_EQ(succValue("x/4/2", 8), 1.0);
    EXPECT_EQ(succValue("x/4*2", 8), 4.0);
}

TEST(ExprPrecedence, ModuloIsFmod) {
    EXPECT_EQ(axiomValue("7%3"), 1.0);
    EXPECT_EQ(succValue("x%3", 7), 1.0);
    EXPECT_EQ(succValue("x%2", 7.5), 1.5);     // fmod, not integer remainder
    EXPECT_EQ(succValue("-x%3", 7), -1.0);     // sign of the dividend, as C fmod
    EXPECT_EQ(succValue("1+x%3*2", 7), 3.0);   // % binds like *
}

TEST(ExprPrecedence, ComparisonsYieldOneOrZero) {
    EXPECT_EQ(axiomValue("1<2"), 1.0);
    EXPECT_EQ(axiomValue("2<1"), 0.0);
    EXPECT_EQ(succValue("x<2", 1), 1.0);
    EXPECT_EQ(succValue("x<2", 2), 0.0);
    EXPECT_EQ(succValue("x<=2", 2), 1.0);
    EXPECT_EQ(succValue("x<=2", 3), 0.0);
    EXPECT_EQ(succValue("x>2", 3), 1.0);
    EXPECT_EQ(succValue("x>2", 2), 0.0);
    EXPECT_EQ(succValue("x>=2", 2), 1.0);
    EXPECT_EQ(succValue("x>=2", 1), 0.0);
    EXPECT_EQ(succValue("x==2", 2), 1.0);
    EXPECT_EQ(succValue("x==2", 3), 0.0);
    EXPECT_EQ(succValue("x!=2", 3), 1.0);
    EXPECT_EQ(succValue("x!=2", 2), 0.0);
    EXPECT_EQ(succValue("x+1==3", 2), 1.0);  // arithmetic above comparison
    EXPECT_EQ(succValue("(x<3)+(x<4)", 2), 2.0);
}

TEST(ExprPrecedence, LogicalOperators) {
    EXPECT_EQ(axiomValue("1&&0"), 0.0);
    EXPECT_EQ(axiomValue("1||0"), 1.0);
    EXPECT_EQ(axiomValue("!0"), 1.0);
    EXPECT_EQ(axiomValue("!3"), 0.0);
    EXPECT_EQ(succValue("x&&3", 2), 1.0);  // yields 1, not the operand
    EXPECT_EQ(succValue("x&&3", 0), 0.0);
    EXPECT_EQ(succValue("x||0", 5), 1.0);
    EXPECT_EQ(succValue("x||0", 0), 0.0);
    EXPECT_EQ(succValue("!x", 0), 1.0);
    EXPECT_EQ(succValue("!x", -2), 0.0);
    EXPECT_EQ(succValue("x||0&&0", 1), 1.0);   // && above ||
    EXPECT_EQ(succValue("(x||0)&&0", 1), 0.0);
    EXPECT_EQ(succValue("!x+1", 1), 1.0);      // ! applies to x only
    EXPECT_EQ(succValue("x<2&&x>0", 1), 1.0);  // comparison above &&
    EXPECT_EQ(succValue("x<2&&x>0", 3), 0.0);
}

TEST(ExprPrecedence, CSemanticsForChainsAndUnaryOperators) {
    // Comparisons chain as in C: (3>2)>1 is 1>1, false; (1<2)<3 is true.
    EXPECT_EQ(succValue("x>2>1", 3), 0.0);
    EXPECT_EQ(succValue("1<x<3", 2), 1.0);
    EXPECT_EQ(succValue("!x==0", 0), 0.0);  // (!0)==0
    EXPECT_EQ(succValue("+x", 2), 2.0);
    EXPECT_EQ(succValue("--x", 2), 2.0);
    EXPECT_EQ(succValue("2^-x^2", 1), 0.5);  // 2^(-(1^2))
    EXPECT_EQ(succValue("-x^-2", 2), -0.25);
    EXPECT_EQ(succValue("x*-3", 2), -6.0);
    EXPECT_EQ(succValue("x- -3", 2), 5.0);
}

TEST(ExprPrecedence, Ternary) {
    EXPECT_EQ(axiomValue("2>1 ? 10 : 20"), 10.0);
    EXPECT_EQ(succValue("x>1 ? 10 : 20", 2), 10.0);
    EXPECT_EQ(succValue("x>1 ? 10 : 20", 0), 20.0);
    EXPECT_EQ(succValue("0||x ? 5 : 6", 1), 5.0);  // ternary below ||
    EXPECT_EQ(succValue("x>1 ? x*10 : x+20", 3), 30.0);
}

TEST(ExprPrecedence, NestedTernaries) {
    // In the middle operand.
    EXPECT_EQ(succValue("x>1 ? x>5 ? 1 : 2 : 3", 6), 1.0);
    EXPECT_EQ(succValue("x>1 ? x>5 ? 1 : 2 : 3", 3), 2.0);
    EXPECT_EQ(succValue("x>1 ? x>5 ? 1 : 2 : 3", 0), 3.0);
    // In the last operand: right-associative.
    EXPECT_EQ(succValue("x<1 ? 1 : x<2 ? 2 : 3", 0.5), 1.0);
    EXPECT_EQ(succValue("x<1 ? 1 : x<2 ? 2 : 3", 1.5), 2.0);
    EXPECT_EQ(succValue("x<1 ? 1 : x<2 ? 2 : 3", 5), 3.0);
    EXPECT_EQ(axiomValue("0 ? 1 : 0 ? 2 : 3"), 3.0);
}

TEST(ExprPrecedence, TernaryInsideSuccessorParameterList) {
    std::vector<Mod> m = run("axiom: A(2)A(0)\nA(x) --> B(x>1?1:2, 3)C\n", 1);
    std::vector<Mod> want = {{"B", {1, 3}}, {"C", {}}, {"B", {2, 3}}, {"C", {}}};
    EXPECT_EQ(m, want);
}

TEST(ExprPrecedence, TernaryInSuccessorWithProbability) {
    // The ':' of the ternary is inside parentheses; the ':' after the successor is the
    // probability. A single production with a probability always applies.
    std::vector<Mod> m = run("axiom: A(2)\nA(x) --> B(x>1?1:2, 3) : 1\n", 1);
    std::vector<Mod> want = {{"B", {1, 3}}};
    EXPECT_EQ(m, want);
}

TEST(ExprPrecedence, TernaryInCondition) {
    std::vector<Mod> m = run("axiom: A(2)A(0)\nA(x) : (x>1 ? 1 : 0) --> B\n", 1);
    std::vector<Mod> want = {{"B", {}}, {"A", {0}}};
    EXPECT_EQ(m, want);
}

// ---------------------------------------------------------------------------------------------
// Built-in functions (angles in degrees)
// ---------------------------------------------------------------------------------------------

TEST(ExprFunctions, Trigonometry) {
    EXPECT_NEAR(axiomValue("sin(30)"), 0.5, 1e-15);
    EXPECT_NEAR(succValue("sin(x)", 30), 0.5, 1e-15);
    EXPECT_NEAR(succValue("sin(x)", 90), 1.0, 1e-15);
    EXPECT_NEAR(succValue("sin(x)", -30), -0.5, 1e-15);
    EXPECT_NEAR(axiomValue("cos(60)"), 0.5, 1e-15);
    EXPECT_NEAR(succValue("cos(x)", 60), 0.5, 1e-15);
    EXPECT_NEAR(succValue("cos(x)", 180), -1.0, 1e-15);
    EXPECT_NEAR(axiomValue("tan(45)"), 1.0, 1e-15);
    EXPECT_NEAR(succValue("tan(x)", 45), 1.0, 1e-15);
    EXPECT_NEAR(succValue("tan(x)", 60), std::sqrt(3.0), 1e-14);
    EXPECT_NEAR(succValue("tan(x)", -45), -1.0, 1e-15);
}

TEST(ExprFunctions, InverseTrigonometry) {
    EXPECT_NEAR(axiomValue("asin(0.5)"), 30.0, 1e-13);
    EXPECT_NEAR(succValue("asin(x)", 0.5), 30.0, 1e-13);
    EXPECT_NEAR(succValue("asin(x)", -1), -90.0, 1e-13);
    EXPECT_NEAR(axiomValue("acos(0)"), 90.0, 1e-13);
    EXPECT_NEAR(succValue("acos(x)", 0), 90.0, 1e-13);
    EXPECT_NEAR(succValue("acos(x)", 0.5), 60.0, 1e-13);
    EXPECT_NEAR(succValue("acos(x)", 1), 0.0, 1e-13);
    EXPECT_NEAR(axiomValue("atan(1)"), 45.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x)", 1), 45.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x)", -1), -45.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x)", std::sqrt(3.0)), 60.0, 1e-13);
}

TEST(ExprFunctions, AtanWithTwoArgumentsIsArctangentOfYOverX) {
    // cpfg manual 5.1: atan(x,y) returns the arctangent of y/x. The argument order matters:
    // atan(sqrt(3), 1) = atan(1/sqrt(3)) = 30, not 60.
    EXPECT_NEAR(axiomValue("atan(sqrt(3), 1)"), 30.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x, 1)", std::sqrt(3.0)), 30.0, 1e-13);
    EXPECT_NEAR(succValue("atan(1, x)", std::sqrt(3.0)), 60.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x, 2)", 2), 45.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x, -1)", 1), -45.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x, -1)", 1), std::atan(-1.0 / 1.0) * 180 / kPi, 1e-13);
}

TEST(ExprFunctions, AtanWithTwoArgumentsStaysWithinPlusMinus90) {
    // cpfg manual 5.1: "atan(x,y) Return the arctangent of y/x in the range -90 to +90". For
    // x < 0 that is atan(y/x), not atan2(y, x): atan(-1,-1) = atan(1) = 45 (atan2 gives -135),
    // atan(-1, 1) = atan(-1) = -45 (atan2 gives 135).
    EXPECT_NEAR(succValue("atan(x, -1)", -1), 45.0, 1e-13);
    EXPECT_NEAR(succValue("atan(x, 1)", -1), -45.0, 1e-13);
    EXPECT_NEAR(axiomValue("atan(-1, -1)"), 45.0, 1e-13);
}

TEST(ExprFunctions, Atan2IsCOrderYThenX) {
    EXPECT_NEAR(axiomValue("atan2(1, 0)"), 90.0, 1e-13);
    EXPECT_NEAR(succValue("atan2(x, 0)", 1), 90.0, 1e-13);
    EXPECT_NEAR(succValue("atan2(0, x)", -1), 180.0, 1e-13);
    EXPECT_NEAR(succValue("atan2(x, x)", -1), -135.0, 1e-13);
    EXPECT_NEAR(succValue("atan2(1, x)", std::sqrt(3.0)), 30.0, 1e-13);
}

TEST(ExprFunctions, ExpLogSqrtFabs) {
    EXPECT_NEAR(axiomValue("exp(1)"), std::exp(1.0), 1e-15);
    EXPECT_NEAR(succValue("exp(x)", 2), 7.38905609893065, 1e-13);
    EXPECT_EQ(succValue("exp(x)", 0), 1.0);
    EXPECT_NEAR(succValue("log(x)", std::exp(1.0)), 1.0, 1e-15);  // natural logarithm
    EXPECT_EQ(succValue("log(x)", 1), 0.0);
    EXPECT_NEAR(succValue("log(x)", 100), 4.605170185988092, 1e-13);
    EXPECT_EQ(axiomValue("sqrt(16)"), 4.0);
    EXPECT_EQ(succValue("sqrt(x)", 2.25), 1.5);
    EXPECT_EQ(axiomValue("fabs(-3.5)"), 3.5);
    EXPECT_EQ(succValue("fabs(x)", -3.5), 3.5);
    EXPECT_EQ(succValue("fabs(x)", 2), 2.0);
}

TEST(ExprFunctions, Rounding) {
    EXPECT_EQ(axiomValue("floor(-1.5)"), -2.0);
    EXPECT_EQ(succValue("floor(x)", -1.5), -2.0);
    EXPECT_EQ(succValue("floor(x)", 1.5), 1.0);
    EXPECT_EQ(axiomValue("ceil(-1.5)"), -1.0);
    EXPECT_EQ(succValue("ceil(x)", -1.5), -1.0);
    EXPECT_EQ(succValue("ceil(x)", 1.2), 2.0);
    EXPECT_EQ(axiomValue("trunc(-1.7)"), -1.0);
    EXPECT_EQ(succValue("trunc(x)", -1.7), -1.0);
    EXPECT_EQ(succValue("trunc(x)", 1.7), 1.0);
    EXPECT_EQ(axiomValue("sign(-3)"), -1.0);
    EXPECT_EQ(succValue("sign(x)", -3), -1.0);
    EXPECT_EQ(succValue("sign(x)", 0), 0.0);
    EXPECT_EQ(succValue("sign(x)", 0.25), 1.0);
}

TEST(ExprFunctions, MinMax) {
    EXPECT_EQ(axiomValue("min(2, 3)"), 2.0);
    EXPECT_EQ(axiomValue("max(2, 3)"), 3.0);
    EXPECT_EQ(succValue("min(x, 3)", 5), 3.0);
    EXPECT_EQ(succValue("min(x, 3)", -1), -1.0);
    EXPECT_EQ(succValue("max(x, 3)", 5), 5.0);
    EXPECT_EQ(succValue("max(x, -2)", -1), -1.0);
    EXPECT_EQ(succValue("max(min(x, 3), 1)", 7), 3.0);
    EXPECT_EQ(succValue("max(min(x, 3), 1)", 0), 1.0);
}

TEST(ExprFunctions, FunctionsInsideLargerExpressions) {
    EXPECT_NEAR(succValue("2*sin(x)^2 + cos(2*x)", 37), 1.0, 1e-14);  // identity
    EXPECT_NEAR(succValue("sqrt(x*x + 16)", 3), 5.0, 1e-15);
    EXPECT_NEAR(succValue("-sin(x)", 30), -0.5, 1e-15);
    EXPECT_NEAR(succValue("sin(x)*cos(x)", 45), std::sin(deg(45)) * std::cos(deg(45)), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Random functions
// ---------------------------------------------------------------------------------------------

std::string repeated(const std::string& s, int n) {
    std::string out;
    for (int i = 0; i < n; ++i) out += s;
    return out;
}

std::vector<double> successorValues(const std::string& successorParam, int n, uint64_t seed) {
    std::vector<Mod> m =
        run("axiom: " + repeated("A", n) + "\nA --> B(" + successorParam + ")\n", 1, seed);
    std::vector<double> v;
    for (const Mod& x : m) {
        if (x.name != "B" || x.params.size() != 1) {
            ADD_FAILURE() << "unexpected module " << x;
            return {};
        }
        v.push_back(x.params[0]);
    }
    return v;
}

void meanAndVariance(const std::vector<double>& v, double& mean, double& var) {
    mean = 0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    var = 0;
    for (double x : v) var += (x - mean) * (x - mean);
    var /= static_cast<double>(v.size() - 1);
}

TEST(ExprRandom, RanIsUniformOnZeroToX) {
    const int n = 20000;
    std::vector<double> v = successorValues("ran(10)", n, 7);
    ASSERT_EQ(v.size(), static_cast<size_t>(n));
    for (double x : v) {
        ASSERT_GE(x, 0.0);
        ASSERT_LT(x, 10.0);
    }
    double mean = 0, var = 0;
    meanAndVariance(v, mean, var);
    // Uniform on [0,10): mean 5, variance 100/12. The sample mean has sd sqrt(100/12/n); the
    // sample variance of a uniform has sd sqrt((mu4 - sigma^4)/n) with mu4 = 10^4/80.
    double sdMean = std::sqrt(100.0 / 12.0 / n);
    EXPECT_NEAR(mean, 5.0, 3 * sdMean);
    double sdVar = std::sqrt((10000.0 / 80.0 - (100.0 / 12.0) * (100.0 / 12.0)) / n);
    EXPECT_NEAR(var, 100.0 / 12.0, 3 * sdVar);
    // Each module draws its own value.
    std::set<double> distinct(v.begin(), v.end());
    EXPECT_GT(distinct.size(), static_cast<size_t>(n * 0.99));
    // Fraction below 1 (tenth of the range): binomial, p = 0.1.
    double below = 0;
    for (double x : v) below += x < 1.0;
    EXPECT_NEAR(below / n, 0.1, 3 * std::sqrt(0.1 * 0.9 / n));
}

TEST(ExprRandom, RanScalesWithItsArgument) {
    std::vector<Mod> m = run("axiom: " + repeated("A(0.5)", 2000) + "\nA(x) --> B(ran(x))\n", 1, 3);
    ASSERT_EQ(m.size(), 2000u);
    double sum = 0;
    for (const Mod& x : m) {
        ASSERT_GE(x.params[0], 0.0);
        ASSERT_LT(x.params[0], 0.5);
        sum += x.params[0];
    }
    EXPECT_NEAR(sum / 2000, 0.25, 3 * std::sqrt(0.25 / 12.0 / 2000));
}

TEST(ExprRandom, RanInAxiomIsEvaluated) {
    std::vector<Mod> m = run("axiom: A(ran(1))A(ran(1))\n", 0, 5);
    ASSERT_EQ(m.size(), 2u);
    for (const Mod& x : m) {
        EXPECT_GE(x.params[0], 0.0);
        EXPECT_LT(x.params[0], 1.0);
    }
    EXPECT_NE(m[0].params[0], m[1].params[0]);
}

TEST(ExprRandom, NranHasTheGivenMeanAndDeviation) {
    const int n = 20000;
    std::vector<double> v = successorValues("nran(3, 2)", n, 11);
    ASSERT_EQ(v.size(), static_cast<size_t>(n));
    double mean = 0, var = 0;
    meanAndVariance(v, mean, var);
    // Normal(3, 2): sample mean sd 2/sqrt(n); sample variance sd 4*sqrt(2/(n-1)).
    EXPECT_NEAR(mean, 3.0, 3 * 2.0 / std::sqrt(n));
    EXPECT_NEAR(var, 4.0, 3 * 4.0 * std::sqrt(2.0 / (n - 1)));
    // About 68.27% within one sd.
    double within = 0;
    for (double x : v) within += std::fabs(x - 3.0) < 2.0;
    double p = 0.682689492137;
    EXPECT_NEAR(within / n, p, 3 * std::sqrt(p * (1 - p) / n));
}

TEST(ExprRandom, SameSeedSameValuesOtherSeedOtherValues) {
    std::vector<double> a = successorValues("ran(1)", 100, 42);
    std::vector<double> b = successorValues("ran(1)", 100, 42);
    std::vector<double> c = successorValues("ran(1)", 100, 43);
    EXPECT_EQ(a, b);
    EXPECT_NE(a, c);
}

// ---------------------------------------------------------------------------------------------
// Statement blocks (cpfg manual 3.2)
// ---------------------------------------------------------------------------------------------

TEST(ExprBlocks, LocalVariablesInPreBlock) {
    // The manual's example: x=2, s=4 < 10 for y=4; x=4, s=16 for y=8 (no match, copied).
    std::vector<Mod> m = run("axiom: A(4)A(8)\nA(y) : { x=y/2; s=x*x; } s<10 --> B(x)\n", 1);
    std::vector<Mod> want = {{"B", {2}}, {"A", {8}}};
    EXPECT_EQ(m, want);
}

TEST(ExprBlocks, LocalsAreFreshForEveryModule) {
    // A local that one module's block does not assign reads 0, never another module's value.
    std::vector<Mod> m =
        run("axiom: A(20)A(3)\nA(y) : { if (y>10) { z=y; } } * --> B(z)\n", 1);
    std::vector<Mod> want = {{"B", {20}}, {"B", {0}}};
    EXPECT_EQ(m, want);
}

TEST(ExprBlocks, AssigningAFormalParameter) {
    std::vector<Mod> m = run("axiom: A(1)\nA(y) : { y=y+1; } * --> B(y)\n", 1);
    EXPECT_EQ(m, (std::vector<Mod>{{"B", {2}}}));
}

TEST(ExprBlocks, PostBlockRunsOnlyWhenTheConditionHolds) {
    std::vector<Mod> m =
        run("axiom: A(20)A(3)\nA(y) : * { if (y>10) { y=10; } } --> B(y)\n", 1);
    std::vector<Mod> want = {{"B", {10}}, {"B", {3}}};
    EXPECT_EQ(m, want);
    std::vector<Mod> m2 =
        run("axiom: A(1)A(5)\nA(y) : { t=y*2; } t>4 { t=t+100; } --> B(t)\n", 1);
    std::vector<Mod> want2 = {{"A", {1}}, {"B", {110}}};
    EXPECT_EQ(m2, want2);
}

TEST(ExprBlocks, IfElse) {
    std::string g =
        "axiom: A(20)A(3)\n"
        "A(y) : { if (y>10) { y=10; } else { y=y*2; } } * --> B(y)\n";
    std::vector<Mod> want = {{"B", {10}}, {"B", {6}}};
    EXPECT_EQ(run(g, 1), want);
}

TEST(ExprBlocks, ElseIfChain) {
    std::string g =
        "axiom: A(-5)A(0)A(7)\n"
        "A(y) : { if (y<0) { s=-1; } else if (y==0) { s=0; } else { s=1; } } * --> B(s)\n";
    std::vector<Mod> want = {{"B", {-1}}, {"B", {0}}, {"B", {1}}};
    EXPECT_EQ(run(g, 1), want);
}

TEST(ExprBlocks, WhileLoop) {
    // Factorial: 5! = 120, 0! = 1 (the body never runs).
    std::string g =
        "axiom: A(5)A(0)\n"
        "A(n) : { f=1; i=1; while (i<=n) { f=f*i; i=i+1; } } * --> B(f)\n";
    std::vector<Mod> want = {{"B", {120}}, {"B", {1}}};
    EXPECT_EQ(run(g, 1), want);
}

TEST(ExprBlocks, DoWhileRunsItsBodyAtLeastOnce) {
    std::string g =
        "axiom: A(0)A(3)\n"
        "A(n) : { i=0; do { i=i+1; } while (i<n) } * --> B(i)\n";
    std::vector<Mod> want = {{"B", {1}}, {"B", {3}}};
    EXPECT_EQ(run(g, 1), want);
}

TEST(ExprBlocks, NestedLoops) {
    // Sum over i in [1,n], j in [1,i] of 1 = n(n+1)/2: 10 for n = 4.
    std::string g =
        "axiom: A(4)\n"
        "A(n) : { c=0; i=1; while (i<=n) { j=1; while (j<=i) { c=c+1; j=j+1; } i=i+1; } } "
        "* --> B(c)\n";
    std::vector<Mod> want = {{"B", {10}}};
    EXPECT_EQ(run(g, 1), want);
}

TEST(ExprBlocks, BlockSpanningLines) {
    std::string g =
        "axiom: A(3)\n"
        "A(y) : {\n"
        "    x = y + 1;\n"
        "    z = x * x;\n"
        "} z > 10 --> B(x, z)\n";
    std::vector<Mod> want = {{"B", {4, 16}}};
    EXPECT_EQ(run(g, 1), want);
}

// ---------------------------------------------------------------------------------------------
// Global variables (cpfg manual 4.1)
// ---------------------------------------------------------------------------------------------

TEST(ExprGlobals, StartAndEndEachCounter) {
    // The manual's counter: i = 0 at the start, incremented after each step. Step k (1-based)
    // sees i = k-1, so after 3 steps the parameter is 2.
    std::string g =
        "Start: { i=0; }\n"
        "EndEach: { i=i+1; }\n"
        "axiom: A(-1)\n"
        "A(x) --> A(i)\n";
    Result<Grammar> gr = parseGrammarString(g);
    ASSERT_TRUE(gr.ok()) << diagnosticsText(gr.diagnostics);
    DeriveOptions o;
    o.steps = 3;
    Result<std::vector<LString>> all = deriveAllSteps(*gr.value, o);
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    ASSERT_EQ(all.value->size(), 4u);
    EXPECT_EQ((*all.value)[0].paramsOf(0)[0], -1.0);
    for (int k = 1; k <= 3; ++k) EXPECT_EQ((*all.value)[k].paramsOf(0)[0], k - 1.0) << "step " << k;
}

TEST(ExprGlobals, GlobalsInConditionsAndBlocks) {
    std::string g =
        "Start: { i=0; base=100; }\n"
        "StartEach: { i=i+1; }\n"
        "End: { done=i*2; }\n"
        "axiom: A\n"
        "A : i>=3 --> B(base+i)\n"
        "A --> A\n";
    Result<Grammar> gr = parseGrammarString(g);
    ASSERT_TRUE(gr.ok()) << diagnosticsText(gr.diagnostics);
    DeriveOptions o;
    o.steps = 4;
    Result<Derivation> d = Derivation::begin(*gr.value, o);
    ASSERT_TRUE(d.ok()) << diagnosticsText(d.diagnostics);
    // StartEach runs before each step: steps 1 and 2 see i=1,2 (copy), step 3 sees i=3.
    for (int k = 1; k <= 3; ++k) ASSERT_TRUE(d.value->step().empty());
    std::vector<Mod> m = modulesOf(d.value->string(), *gr.value);
    std::vector<Mod> want = {{"B", {103}}};
    EXPECT_EQ(m, want);
    ASSERT_TRUE(d.value->step().empty());
    ASSERT_TRUE(d.value->finish().empty());
    const std::vector<std::string>& names = gr.value->globals;
    auto slot = [&](const std::string& n) {
        for (size_t k = 0; k < names.size(); ++k)
            if (names[k] == n) return static_cast<int>(k);
        return -1;
    };
    ASSERT_GE(slot("i"), 0);
    ASSERT_GE(slot("done"), 0);
    EXPECT_EQ(d.value->globals()[slot("i")], 4.0);
    EXPECT_EQ(d.value->globals()[slot("done")], 8.0);
}

TEST(ExprGlobals, ProductionsAssigningGlobalsRunInStringOrder) {
    // A production that writes a global sees the writes of the modules before it (cpfg
    // processes the string from left to right).
    std::string g =
        "Start: { c=0; }\n"
        "axiom: AAXA\n"
        "A : * { c=c+1; } --> B(c)\n";
    std::vector<Mod> want = {{"B", {1}}, {"B", {2}}, {"X", {}}, {"B", {3}}};
    EXPECT_EQ(run(g, 1), want);
}

TEST(ExprGlobals, AxiomParameterReadsStartBlock) {
    std::vector<Mod> m = run("Start: { k=6; }\naxiom: A(k*7)\n", 0);
    std::vector<Mod> want = {{"A", {42}}};
    EXPECT_EQ(m, want);
}

// ---------------------------------------------------------------------------------------------
// #define constants and function-like macros
// ---------------------------------------------------------------------------------------------

TEST(ExprDefines, Constants) {
    std::string g =
        "#define N 5\n"
        "#define R 1.5\n"
        "axiom: A(N*2)\n"
        "A(x) --> B(x+N, R*x)\n";
    EXPECT_EQ(run(g, 0), (std::vector<Mod>{{"A", {10}}}));
    EXPECT_EQ(run(g, 1), (std::vector<Mod>{{"B", {15, 15}}}));
}

TEST(ExprDefines, FunctionLikeMacro) {
    // br(o,i) = (100*i/(N-1)) with N = 5: br(0,3) = 75.
    std::string g =
        "#define N 5\n"
        "#define br(o,i) (100*i/(N-1))\n"
        "axiom: A(br(0,3))\n"
        "A(x) --> B(br(1,x/25))\n";
    EXPECT_EQ(run(g, 0), (std::vector<Mod>{{"A", {75}}}));
    EXPECT_EQ(run(g, 1), (std::vector<Mod>{{"B", {75}}}));  // br(1, 3) = 75
}

TEST(ExprDefines, MacroArgumentsAreSubstitutedAsText) {
    // As the C preprocessor does: br(0,1+1) is (100*1+1/(N-1)) = 100.25, not 50.
    std::string g =
        "#define N 5\n"
        "#define br(o,i) (100*i/(N-1))\n"
        "axiom: A(br(0,1+1))\n";
    EXPECT_EQ(run(g, 0), (std::vector<Mod>{{"A", {100.25}}}));
}

TEST(ExprDefines, MacroUsingAnotherMacro) {
    std::string g =
        "#define TWO 2\n"
        "#define SQ(a) ((a)*(a))\n"
        "#define QUAD(a) (SQ(a)*SQ(a))\n"
        "axiom: A(QUAD(TWO+1))\n";
    EXPECT_EQ(run(g, 0), (std::vector<Mod>{{"A", {81}}}));
}

}  // namespace
}  // namespace sylva::lsys
