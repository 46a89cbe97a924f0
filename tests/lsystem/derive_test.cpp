// Derivation semantics: parallel rewriting, conditions, context matching with branch skipping
// (ABOP section 1.8), stochastic choice, cut, decomposition, homomorphism, provenance,
// determinism across thread counts, errors during derivation and query modules.
//
// Expected strings are worked by hand in the comments; statistical checks use the binomial
// standard deviation of the expected frequency; sizes use closed forms derived here.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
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

Grammar parseOk(const std::string& text) {
    Result<Grammar> g = parseGrammarString(text);
    if (!g.ok()) {
        ADD_FAILURE() << "parse failed for:\n" << text << "\n" << diagnosticsText(g.diagnostics);
        return parseGrammarString("axiom: X\n").value.value();
    }
    return std::move(*g.value);
}

DeriveOptions steps(int n) {
    DeriveOptions o;
    o.steps = n;
    return o;
}

/// Text of the string derived in `n` steps, or "error: ..." so that failures show in the diff.
std::string derived(const std::string& grammar, int n, DeriveOptions o = {}) {
    Grammar g = parseOk(grammar);
    o.steps = n;
    Result<LString> s = derive(g, o);
    if (!s.ok()) return "error: " + diagnosticsText(s.diagnostics);
    return toText(*s.value, g);
}

std::string interpretedText(const std::string& grammar, int n, DeriveOptions o = {}) {
    Grammar g = parseOk(grammar);
    o.steps = n;
    Result<LString> s = derive(g, o);
    if (!s.ok()) return "error: " + diagnosticsText(s.diagnostics);
    Result<LString> h = applyHomomorphism(g, *s.value, o);
    if (!h.ok()) return "error: " + diagnosticsText(h.diagnostics);
    return toText(*h.value, g);
}

std::string repeated(const std::string& s, int n) {
    std::string out;
    for (int i = 0; i < n; ++i) out += s;
    return out;
}

std::vector<uint32_t> originOf(const LString& s) {
    return std::vector<uint32_t>(s.origin.begin(), s.origin.end());
}

/// Bitwise equality including provenance.
bool sameBytes(const LString& a, const LString& b) {
    auto eq = [](const auto& x, const auto& y) {
        using T = typename std::decay_t<decltype(x)>::value_type;
        return x.size() == y.size() &&
               (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(T)) == 0);
    };
    return eq(a.sym, b.sym) && eq(a.paramStart, b.paramStart) && eq(a.params, b.params) &&
           eq(a.origin, b.origin);
}

// ---------------------------------------------------------------------------------------------
// Parallel rewriting
// ---------------------------------------------------------------------------------------------

TEST(DeriveRewriting, AllModulesAreReplacedAtOnce) {
    // A->B and B->A swap in one step: AB -> BA (sequential rewriting would give AA or BB).
    EXPECT_EQ(derived("axiom: AB\nA --> B\nB --> A\n", 1), "BA");
    EXPECT_EQ(derived("axiom: AB\nA --> B\nB --> A\n", 2), "AB");
}

TEST(DeriveRewriting, FirstMatchingProductionInFileOrder) {
    EXPECT_EQ(derived("axiom: A\nA --> B\nA --> C\n", 1), "B");
    EXPECT_EQ(derived("axiom: A\nA --> C\nA --> B\n", 1), "C");
    // A failing condition passes on to the next production.
    EXPECT_EQ(derived("axiom: A(1)A(7)\nA(x) : x>5 --> B\nA(x) --> C\n", 1), "CB");
}

TEST(DeriveRewriting, UnmatchedModulesAreCopied) {
    EXPECT_EQ(derived("axiom: AX(2,3)B[+C]\nA --> AA\n", 1), "AAX(2,3)B[+C]");
    EXPECT_EQ(derived("axiom: A(3)\nA(x) : x>5 --> B\n", 1), "A(3)");
}

TEST(DeriveRewriting, ProductionsMatchSymbolAndParameterCount) {
    EXPECT_EQ(derived("axiom: A A(1) A(1,2)\nA(x) --> B(x)\nA --> C\n", 1), "CB(1)A(1,2)");
    EXPECT_EQ(derived("axiom: A(1,2) A(5)\nA(x,y) --> B(y,x)\n", 1), "B(2,1)A(5)");
}

TEST(DeriveRewriting, EmptySuccessorErases) {
    EXPECT_EQ(derived("axiom: ABA\nA --> *\n", 1), "B");
    EXPECT_EQ(derived("axiom: A\nA --> *\n", 1), "");
}

TEST(DeriveRewriting, Conditions) {
    std::string g =
        "axiom: A(1)\n"
        "A(x) : x<4 --> A(x+1)B(x)\n"
        "A(x) : x>=4 --> C\n";
    EXPECT_EQ(derived(g, 1), "A(2)B(1)");
    EXPECT_EQ(derived(g, 3), "A(4)B(3)B(2)B(1)");
    EXPECT_EQ(derived(g, 4), "CB(3)B(2)B(1)");
    // `*` is the always-true condition.
    EXPECT_EQ(derived("axiom: A\nA : * --> B\n", 1), "B");
    // A condition that is constant 0 never applies.
    EXPECT_EQ(derived("axiom: A\nA : 0 --> B\n", 1), "A");
}

// ---------------------------------------------------------------------------------------------
// Context-sensitive matching (ABOP section 1.8)
// ---------------------------------------------------------------------------------------------

TEST(DeriveContext, LeftContextSkipsBranchesAndStepsOutAtOpenBracket) {
    // In A[B]C the left context of C is A (the branch [B] is skipped) and the left context of
    // B is A (stepping out of its branch at '[').
    EXPECT_EQ(derived("axiom: A[B]C\nA < C --> X\n", 1), "A[B]X");
    EXPECT_EQ(derived("axiom: A[B]C\nA < B --> Y\n", 1), "A[Y]C");
    EXPECT_EQ(derived("axiom: A[B]C\nB < C --> Q\n", 1), "A[B]C");
}

TEST(DeriveContext, RightContextSkipsBranchesAndFailsAtCloseBracket) {
    // The right context of A in A[B]C is C; B's right neighbour is the ']' that closes its
    // branch, so B has no right context.
    EXPECT_EQ(derived("axiom: A[B]C\nA > C --> Z\n", 1), "Z[B]C");
    EXPECT_EQ(derived("axiom: A[B]C\nA > B --> Q\n", 1), "A[B]C");
    EXPECT_EQ(derived("axiom: A[B]C\nB > C --> Q\n", 1), "A[B]C");
}

TEST(DeriveContext, AllThreeTogether) {
    std::string g =
        "axiom: A[B]C\n"
        "A < C --> X\n"
        "A < B --> Y\n"
        "A > C --> Z\n";
    EXPECT_EQ(derived(g, 1), "Z[Y]X");
}

TEST(DeriveContext, NestedBranches) {
    // A[B[C]D]E: left(E) = A, left(D) = B (skip [C]), left(C) = B (out of [), left(B) = A,
    // right(B) = D (skip [C]), right(D) = fails at ']', right(A) = E.
    const std::string axiom = "axiom: A[B[C]D]E\n";
    EXPECT_EQ(derived(axiom + "A < E --> p\n", 1), "A[B[C]D]p");
    EXPECT_EQ(derived(axiom + "B < D --> q\n", 1), "A[B[C]q]E");
    EXPECT_EQ(derived(axiom + "B < C --> r\n", 1), "A[B[r]D]E");
    EXPECT_EQ(derived(axiom + "A < B --> s\n", 1), "A[s[C]D]E");
    EXPECT_EQ(derived(axiom + "B > D --> t\n", 1), "A[t[C]D]E");
    EXPECT_EQ(derived(axiom + "D > E --> u\n", 1), "A[B[C]D]E");
    EXPECT_EQ(derived(axiom + "A > E --> v\n", 1), "v[B[C]D]E");
    EXPECT_EQ(derived(axiom + "C < E --> w\nD < E --> w\n", 1), "A[B[C]D]E");
}

TEST(DeriveContext, MultiModuleContexts) {
    // Left context AB of D in A[B[C]D]E: D -> B (skip [C]) -> A (out of the branch).
    EXPECT_EQ(derived("axiom: A[B[C]D]E\nAB < D --> X\n", 1), "A[B[C]X]E");
    EXPECT_EQ(derived("axiom: A[B[C]D]E\nBA < D --> X\n", 1), "A[B[C]D]E");
    // Right context BC of X in X[Y]B[Z]C: skip [Y], B, skip [Z], C.
    EXPECT_EQ(derived("axiom: X[Y]B[Z]C\nX > BC --> W\n", 1), "W[Y]B[Z]C");
    EXPECT_EQ(derived("axiom: X[Y]B[Z]C\nX > CB --> W\n", 1), "X[Y]B[Z]C");
}

TEST(DeriveContext, ContextsUseTheOldString) {
    // Every module sees its neighbours as they were before the step: in ABC, B has left
    // context A and right context C in the old string, so B -> X (the context production
    // comes first), while A -> C and C is copied: CXC.
    EXPECT_EQ(derived("axiom: ABC\nA < B > C --> X\nA --> C\nB --> A\n", 1), "CXC");
}

TEST(DeriveContext, Ignore) {
    std::string g =
        "ignore: + -\n"
        "axiom: A+B-C\n"
        "B < C --> X\n"
        "A > B --> Y\n"
        "A < C --> Q\n";
    EXPECT_EQ(derived(g, 1), "Y+B-X");
}

TEST(DeriveContext, Consider) {
    // Only A and C count: B is skipped.
    std::string g =
        "consider: A C\n"
        "axiom: ABC\n"
        "A < C --> X\n"
        "C > A --> Q\n";
    EXPECT_EQ(derived(g, 1), "ABX");
    EXPECT_EQ(derived("axiom: ABC\nA < C --> X\n", 1), "ABC");
}

TEST(DeriveContext, IgnoredSymbolsAndBranchesTogether) {
    // A+[B]+C with ignore: +: left(C) skips +, the branch [B] and + to reach A; right(A)
    // likewise reaches C.
    std::string g =
        "ignore: +\n"
        "axiom: A+[B]+C\n"
        "A < C --> X\n"
        "A > C --> Y\n";
    EXPECT_EQ(derived(g, 1), "Y+[B]+X");
}

TEST(DeriveContext, DecompositionMatchesContexts) {
    EXPECT_EQ(derived("axiom: ABA\ndecomposition\nA > B --> X\n", 0), "XBA");
}

TEST(DeriveContext, ContextsBindParameters) {
    std::string g =
        "axiom: A(1)B(2)C(4)\n"
        "A(x) < B(y) > C(z) --> B(x+y+z)\n";
    EXPECT_EQ(derived(g, 1), "A(1)B(7)C(4)");
    // Through an ignored symbol and skipped branches.
    std::string g2 =
        "ignore: +\n"
        "axiom: A(1)[D]B(2)+[E]C(4)\n"
        "A(x) < B(y) > C(z) --> B(x+y+z)\n";
    EXPECT_EQ(derived(g2, 1), "A(1)[D]B(7)+[E]C(4)");
    // Multi-module contexts bind in text order.
    std::string g3 =
        "axiom: P(1)Q(10)R(100)S(1000)\n"
        "P(a)Q(b) < R(c) > S(d) --> R(a+2*b+3*c+4*d)\n";
    EXPECT_EQ(derived(g3, 1), "P(1)Q(10)R(4321)S(1000)");
}

TEST(DeriveContext, ContextParameterCountMustMatch) {
    EXPECT_EQ(derived("axiom: A B\nA(x) < B --> X\n", 1), "AB");
    EXPECT_EQ(derived("axiom: A(1) B\nA(x) < B --> X(x)\n", 1), "A(1)X(1)");
    EXPECT_EQ(derived("axiom: B C(1,2)\nB > C(x) --> X\n", 1), "BC(1,2)");
}

TEST(DeriveContext, ContextAndConditionTogether) {
    std::string g =
        "axiom: A(1)B(5)A(9)B(5)\n"
        "A(x) < B(y) : x>y --> C\n";
    EXPECT_EQ(derived(g, 1), "A(1)B(5)A(9)C");
}

// ---------------------------------------------------------------------------------------------
// Stochastic choice
// ---------------------------------------------------------------------------------------------

/// Fraction of modules named `name` after one step over `n` copies of A.
double fractionOf(const std::string& productions, const std::string& name, int n,
                  uint64_t seed) {
    Grammar g = parseOk("axiom: " + repeated("A", n) + "\n" + productions);
    DeriveOptions o;
    o.steps = 1;
    o.seed = seed;
    Result<LString> s = derive(g, o);
    if (!s.ok()) {
        ADD_FAILURE() << diagnosticsText(s.diagnostics);
        return -1;
    }
    EXPECT_EQ(s.value->size(), static_cast<size_t>(n));
    int64_t id = g.symbolId(name);
    double c = 0;
    for (size_t i = 0; i < s.value->size(); ++i) c += s.value->sym[i] == static_cast<uint32_t>(id);
    return c / n;
}

TEST(DeriveStochastic, WeightsAreNormalised) {
    const int n = 20000;
    double sd = std::sqrt(0.75 * 0.25 / n);
    EXPECT_NEAR(fractionOf("A --> B : 1\nA --> C : 3\n", "C", n, 1), 0.75, 3 * sd);
    EXPECT_NEAR(fractionOf("A --> B : 25\nA --> C : 75\n", "C", n, 2), 0.75, 3 * sd);
    EXPECT_NEAR(fractionOf("A --> B : 0.1\nA --> C : 0.3\n", "C", n, 3), 0.75, 3 * sd);
    double sd2 = std::sqrt(0.4 * 0.6 / n);
    EXPECT_NEAR(fractionOf("A --> B : 40\nA --> C : 60\n", "B", n, 4), 0.4, 3 * sd2);
    // Three successors with weights 1:2:7.
    std::string three = "A --> B : 1\nA --> C : 2\nA --> D : 7\n";
    EXPECT_NEAR(fractionOf(three, "B", n, 5), 0.1, 3 * std::sqrt(0.1 * 0.9 / n));
    EXPECT_NEAR(fractionOf(three, "C", n, 5), 0.2, 3 * std::sqrt(0.2 * 0.8 / n));
    EXPECT_NEAR(fractionOf(three, "D", n, 5), 0.7, 3 * std::sqrt(0.7 * 0.3 / n));
}

TEST(DeriveStochastic, OnlyMatchingProductionsTakePart) {
    // The first production's condition fails for A(0): all modules take the second.
    std::string g0 = "axiom: " + repeated("A(0)", 500) +
                     "\nA(x) : x>0 --> B : 1\nA(x) --> C : 1\n";
    EXPECT_EQ(derived(g0, 1), repeated("C", 500));
    // For A(1) both match with equal weights.
    const int n = 20000;
    Grammar g = parseOk("axiom: " + repeated("A(1)", n) +
                        "\nA(x) : x>0 --> B : 1\nA(x) --> C : 1\n");
    Result<LString> s = derive(g, steps(1));
    ASSERT_TRUE(s.ok());
    double b = 0;
    for (size_t i = 0; i < s.value->size(); ++i) b += s.value->sym[i] == g.symbolId("B");
    EXPECT_NEAR(b / n, 0.5, 3 * std::sqrt(0.25 / n));
}

TEST(DeriveStochastic, SameSeedSameStringOtherSeedOtherString) {
    std::string g = "axiom: " + repeated("A", 200) + "\nA --> B : 1\nA --> C : 1\n";
    DeriveOptions a;
    a.seed = 9;
    DeriveOptions b;
    b.seed = 10;
    EXPECT_EQ(derived(g, 1, a), derived(g, 1, a));
    EXPECT_NE(derived(g, 1, a), derived(g, 1, b));
    // The grammar's seed: statement is used when no override is given.
    std::string gs = "seed: 9\n" + g;
    EXPECT_EQ(derived(gs, 1), derived(g, 1, a));
}

TEST(DeriveStochastic, ChosenProductionsPreBlockRunsOnce) {
    // cpfg manual 3.2: the before-statements run each time the predecessor matches, once per
    // production tried. One module and one (stochastic) production: c goes from 0 to 1, and
    // the successor sees c = 1. Running the chosen production's block again to rebind its
    // frame would count twice (B(2), c = 2).
    Grammar g = parseOk(
        "Start: { c=0; }\n"
        "axiom: A\n"
        "A : { c=c+1; } * --> B(c) : 1\n");
    Result<Derivation> d = Derivation::begin(g, steps(1));
    ASSERT_TRUE(d.ok());
    ASSERT_TRUE(d.value->step().empty());
    EXPECT_EQ(toText(d.value->string(), g), "B(1)");
    ASSERT_EQ(g.globals.size(), 1u);
    EXPECT_EQ(d.value->globals()[0], 1.0);
}

TEST(DeriveStochastic, PreBlocksOfEveryMatchingProductionRun) {
    // Both productions match and each runs its before-statements once; whichever is chosen,
    // c = 1 + 10 = 11 afterwards. Checked over many seeds so that both get chosen.
    std::set<std::string> seen;
    for (uint64_t seed = 1; seed <= 40; ++seed) {
        Grammar g = parseOk(
            "Start: { c=0; }\n"
            "axiom: A\n"
            "A : { c=c+1; } * --> B : 1\n"
            "A : { c=c+10; } * --> C : 1\n");
        DeriveOptions o = steps(1);
        o.seed = seed;
        Result<Derivation> d = Derivation::begin(g, o);
        ASSERT_TRUE(d.ok());
        ASSERT_TRUE(d.value->step().empty());
        seen.insert(toText(d.value->string(), g));
        EXPECT_EQ(d.value->globals()[0], 11.0) << "seed " << seed;
    }
    EXPECT_EQ(seen, (std::set<std::string>{"B", "C"}));
}

// ---------------------------------------------------------------------------------------------
// Cut
// ---------------------------------------------------------------------------------------------

TEST(DeriveCut, RemovesTheRestOfItsBranch) {
    EXPECT_EQ(derived("axiom: A[BC[D]E]F\nB --> %\n", 1), "A[]F");
    EXPECT_EQ(derived("axiom: A[C[B]D]E\nB --> %\n", 1), "A[C[]D]E");
    EXPECT_EQ(derived("axiom: A[C[BX]D]E\nB --> Y%Z[W]\n", 1), "A[C[Y]D]E");
}

TEST(DeriveCut, RemovesToTheEndWhenNotInABranch) {
    EXPECT_EQ(derived("axiom: ABC[D]E\nB --> %\n", 1), "A");
    EXPECT_EQ(derived("axiom: ABC\nB --> X%\n", 1), "AX");
}

TEST(DeriveCut, CutInTheAxiom) {
    EXPECT_EQ(derived("axiom: A[B%C]D%E\n", 0), "A[B]D");
}

// ---------------------------------------------------------------------------------------------
// Decomposition
// ---------------------------------------------------------------------------------------------

TEST(DeriveDecomposition, AppliedAfterEachStepAndKept) {
    // Step 1: A -> AB, decomposed to ACD. Step 2: A -> AB, C -> E, D copied: ABED, decomposed
    // to ACDED. Step 3: ABEDED -> ACDEDED.
    std::string g =
        "axiom: A\n"
        "A --> AB\n"
        "C --> E\n"
        "decomposition\n"
        "B --> CD\n";
    EXPECT_EQ(derived(g, 0), "A");
    EXPECT_EQ(derived(g, 1), "ACD");
    EXPECT_EQ(derived(g, 2), "ACDED");
    EXPECT_EQ(derived(g, 3), "ACDEDED");
}

TEST(DeriveDecomposition, AppliedToTheAxiom) {
    EXPECT_EQ(derived("axiom: AB\ndecomposition\nB --> CC\n", 0), "ACC");
}

TEST(DeriveDecomposition, MaximumDepth) {
    std::string body =
        "B --> C\n"
        "C --> D\n"
        "D --> E\n";
    std::string head = "axiom: A\nA --> B\ndecomposition\n";
    EXPECT_EQ(derived(head + body, 1), "C");  // default depth 1
    EXPECT_EQ(derived(head + "maximum depth: 2\n" + body, 1), "D");
    EXPECT_EQ(derived(head + "maximum depth: 3\n" + body, 1), "E");
    EXPECT_EQ(derived(head + "maximum depth: 10\n" + body, 1), "E");  // stops when done
}

TEST(DeriveDecomposition, RecursionLimitedByDepth) {
    std::string g =
        "axiom: B(5)\n"
        "decomposition\n"
        "maximum depth: 3\n"
        "B(n) : n>0 --> XB(n-1)\n";
    EXPECT_EQ(derived(g, 0), "XXXB(2)");
}

// ---------------------------------------------------------------------------------------------
// Homomorphism
// ---------------------------------------------------------------------------------------------

TEST(DeriveHomomorphism, AppliedOnlyForInterpretation) {
    std::string text =
        "axiom: A\n"
        "A --> AB\n"
        "F --> G\n"
        "homomorphism\n"
        "B --> F\n";
    // The derivation never sees F (so F --> G never applies).
    EXPECT_EQ(derived(text, 2), "ABB");
    EXPECT_EQ(interpretedText(text, 2), "AFF");

    Grammar g = parseOk(text);
    Result<Derivation> d = Derivation::begin(g, steps(2));
    ASSERT_TRUE(d.ok());
    ASSERT_TRUE(d.value->step().empty());
    Result<LString> i1 = d.value->interpreted();
    ASSERT_TRUE(i1.ok());
    EXPECT_EQ(toText(*i1.value, g), "AF");
    EXPECT_EQ(toText(d.value->string(), g), "AB");  // not kept
    ASSERT_TRUE(d.value->step().empty());
    EXPECT_EQ(toText(d.value->string(), g), "ABB");
    Result<LString> i2 = d.value->interpreted();
    ASSERT_TRUE(i2.ok());
    EXPECT_EQ(toText(*i2.value, g), "AFF");
}

TEST(DeriveHomomorphism, MaximumDepth) {
    std::string head = "axiom: ABB\nhomomorphism\n";
    std::string body = "B --> C\nC --> D\n";
    EXPECT_EQ(interpretedText(head + body, 0), "ACC");
    EXPECT_EQ(interpretedText(head + "maximum depth: 2\n" + body, 0), "ADD");
}

TEST(DeriveHomomorphism, ContextsAreMatchedInTheDerivedString) {
    // cpfg manual 4.3.2. Pass 1: F -> G P(0,0). Pass 2: G's right context is the module that
    // followed F in the derived string: P(1,5) (y=5 > 3, so G -> f) for the first G, P(1,1)
    // for the second; never the P(0,0) the homomorphism inserted.
    std::string g =
        "axiom: F P(1,5) F P(1,1)\n"
        "homomorphism\n"
        "maximum depth: 2\n"
        "F --> G P(0,0)\n"
        "G > P(x,y) : y > 3 --> f\n";
    EXPECT_EQ(interpretedText(g, 0), "fP(0,0)P(1,5)GP(0,0)P(1,1)");
}

TEST(DeriveHomomorphism, HasItsOwnSeed) {
    std::string axiom = "axiom: " + repeated("A", 20) + "\n";
    std::string own = axiom + "homomorphism\nseed: 7\nA --> F(ran(1))\n";
    std::string own8 = axiom + "homomorphism\nseed: 8\nA --> F(ran(1))\n";
    std::string shared = axiom + "homomorphism\nA --> F(ran(1))\n";
    DeriveOptions s1;
    s1.seed = 1;
    DeriveOptions s2;
    s2.seed = 2;
    // With its own seed the homomorphism ignores the derivation's seed...
    EXPECT_EQ(interpretedText(own, 0, s1), interpretedText(own, 0, s2));
    // ... and follows its own.
    EXPECT_NE(interpretedText(own, 0, s1), interpretedText(own8, 0, s1));
    // Without one, it follows the derivation's seed.
    EXPECT_NE(interpretedText(shared, 0, s1), interpretedText(shared, 0, s2));
    // The main seed: statement is not taken as the homomorphism's.
    std::string withMain = "seed: 3\n" + own;
    EXPECT_EQ(interpretedText(withMain, 0), interpretedText(own, 0, s1));
}

TEST(DeriveHomomorphism, ReadsGlobalVariables) {
    // Names in homomorphism productions resolve to the global variables as in the L-system
    // productions (issue section 2): after Start sets len=2 the interpreted string is F(2),
    // and after two steps of EndEach: { i=i+1; } it is G(2).
    Grammar g = parseOk(
        "Start: { len=2; i=0; }\n"
        "EndEach: { i=i+1; }\n"
        "axiom: AB\n"
        "homomorphism\n"
        "A --> F(len)\n"
        "B --> G(i)\n");
    Result<Derivation> d = Derivation::begin(g, steps(2));
    ASSERT_TRUE(d.ok());
    Result<LString> h0 = d.value->interpreted();
    ASSERT_TRUE(h0.ok());
    EXPECT_EQ(toText(*h0.value, g), "F(2)G(0)");
    ASSERT_TRUE(d.value->step().empty());
    ASSERT_TRUE(d.value->step().empty());
    Result<LString> h2 = d.value->interpreted();
    ASSERT_TRUE(h2.ok());
    EXPECT_EQ(toText(*h2.value, g), "F(2)G(2)");
}

TEST(DeriveHomomorphism, ContextsSkipIgnoredSymbols) {
    std::string g =
        "ignore: +\n"
        "axiom: F+P(1,5)F+P(1,1)\n"
        "homomorphism\n"
        "F > P(x,y) : y>3 --> f\n";
    EXPECT_EQ(interpretedText(g, 0), "f+P(1,5)F+P(1,1)");
}

// ---------------------------------------------------------------------------------------------
// Provenance
// ---------------------------------------------------------------------------------------------

TEST(DeriveProvenance, OriginIsTheProducingModule) {
    // Step 1 from AB: A -> AC (0,0), B -> DB (1,1). Step 2 from ACDB: A -> AC (0,0), C (1),
    // D (2), B -> DB (3,3).
    Grammar g = parseOk("axiom: AB\nA --> AC\nB --> DB\n");
    DeriveOptions o = steps(2);
    o.provenance = true;
    Result<std::vector<LString>> all = deriveAllSteps(g, o);
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    ASSERT_EQ(all.value->size(), 3u);
    EXPECT_EQ(originOf((*all.value)[0]), (std::vector<uint32_t>{0, 1}));
    EXPECT_EQ(toText((*all.value)[1], g), "ACDB");
    EXPECT_EQ(originOf((*all.value)[1]), (std::vector<uint32_t>{0, 0, 1, 1}));
    EXPECT_EQ(toText((*all.value)[2], g), "ACCDDB");
    EXPECT_EQ(originOf((*all.value)[2]), (std::vector<uint32_t>{0, 0, 1, 2, 3, 3}));
}

TEST(DeriveProvenance, ThroughDecomposition) {
    // Step 1: A C B [0,0,1]; pass 1 C -> DE: A D E B [0,0,0,1]; pass 2 D -> FG: A F G E B
    // [0,0,0,0,1]. Step 2 from AFGEB: A C F G E B [0,0,1,2,3,4]; pass 1: A D E F G E B
    // [0,0,0,1,2,3,4]; pass 2: A F G E F G E B [0,0,0,0,1,2,3,4].
    Grammar g = parseOk(
        "axiom: AB\n"
        "A --> AC\n"
        "decomposition\n"
        "maximum depth: 2\n"
        "C --> DE\n"
        "D --> FG\n");
    DeriveOptions o = steps(2);
    o.provenance = true;
    Result<std::vector<LString>> all = deriveAllSteps(g, o);
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    EXPECT_EQ(toText((*all.value)[1], g), "AFGEB");
    EXPECT_EQ(originOf((*all.value)[1]), (std::vector<uint32_t>{0, 0, 0, 0, 1}));
    EXPECT_EQ(toText((*all.value)[2], g), "AFGEFGEB");
    EXPECT_EQ(originOf((*all.value)[2]), (std::vector<uint32_t>{0, 0, 0, 0, 1, 2, 3, 4}));
}

TEST(DeriveProvenance, DecompositionOfTheAxiomKeepsAxiomIndices) {
    Grammar g = parseOk("axiom: AB\ndecomposition\nA --> XY\n");
    DeriveOptions o = steps(0);
    o.provenance = true;
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(toText(*s.value, g), "XYB");
    EXPECT_EQ(originOf(*s.value), (std::vector<uint32_t>{0, 0, 1}));
}

TEST(DeriveProvenance, ThroughCut) {
    // A -> [X%Y]Z: [ X % Y ] Z B, cut to [ X ] Z B, all from A (0) but B (1).
    Grammar g = parseOk("axiom: AB\nA --> [X%Y]Z\n");
    DeriveOptions o = steps(1);
    o.provenance = true;
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(toText(*s.value, g), "[X]ZB");
    EXPECT_EQ(originOf(*s.value), (std::vector<uint32_t>{0, 0, 0, 0, 1}));
}

TEST(DeriveProvenance, ParametricAndContextSensitive) {
    // A(x) < B(y) -> B(x+y)C: B(1) at index 1 becomes B(1)C (its left neighbour A(0)), the
    // second B keeps its left context A(0) too.
    Grammar g = parseOk(
        "axiom: A(0)B(1)A(0)B(2)\n"
        "A(x) < B(y) --> B(x+y)C\n"
        "A(x) --> *\n");
    DeriveOptions o = steps(1);
    o.provenance = true;
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(toText(*s.value, g), "B(1)CB(2)C");
    EXPECT_EQ(originOf(*s.value), (std::vector<uint32_t>{1, 1, 3, 3}));
}

TEST(DeriveProvenance, EmptyWhenOff) {
    Grammar g = parseOk("axiom: AB\nA --> AC\n");
    Result<LString> s = derive(g, steps(2));
    ASSERT_TRUE(s.ok());
    EXPECT_TRUE(s.value->origin.empty());
}

// ---------------------------------------------------------------------------------------------
// Determinism across thread counts and runs
// ---------------------------------------------------------------------------------------------

void expectSameForAllThreadCounts(const Grammar& g, int n, uint64_t seed, size_t minSize,
                                  bool provenance) {
    std::vector<LString> results;
    for (unsigned threads : {1u, 2u, 8u, 1u, 8u}) {
        DeriveOptions o = steps(n);
        o.seed = seed;
        o.threads = threads;
        o.provenance = provenance;
        Result<LString> s = derive(g, o);
        ASSERT_TRUE(s.ok()) << diagnosticsText(s.diagnostics);
        results.push_back(std::move(*s.value));
    }
    // The last step's input must exceed the engine's parallel threshold (65536 modules).
    ASSERT_GE(results[0].size(), minSize);
    for (size_t k = 1; k < results.size(); ++k) {
        EXPECT_TRUE(sameModules(results[0], results[k])) << "run " << k;
        EXPECT_TRUE(sameBytes(results[0], results[k])) << "run " << k;
    }
}

TEST(DeriveDeterminism, BracketedD0LAcrossThreadCounts) {
    // Fig 1.24a, n = 8. Each F writes 11 modules (5 F), the others copy: F(n) = 5^n and
    // L(n) = 1 + 10 (5^n - 1) / 4, so L(7) = 195311 (the input of step 8) and L(8) = 976561.
    Grammar g = parseOk("axiom: F\nF --> F[+F]F[-F]F\n");
    expectSameForAllThreadCounts(g, 8, 0, 976561, false);
    expectSameForAllThreadCounts(g, 8, 0, 976561, true);
    Result<LString> s = derive(g, steps(8));
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s.value->size(), 976561u);
    size_t f = 0;
    for (size_t i = 0; i < s.value->size(); ++i) f += s.value->sym[i] == g.symbolId("F");
    EXPECT_EQ(f, 390625u);
}

TEST(DeriveDeterminism, StochasticWithRandomParametersAcrossThreadCounts) {
    // Both successors have five F, so F(n) = 5^n and the string is 976561 modules at n = 8.
    Grammar g = parseOk(
        "axiom: F(1)\n"
        "F(x) --> F(x*ran(1))[+F(ran(2))]F(x)[-F(nran(0,1))]F(x) : 1\n"
        "F(x) --> F(x)[-F(x)]F(x+1)[+F(ran(x+1))]F(x) : 2\n");
    expectSameForAllThreadCounts(g, 8, 1234, 976561, false);
    expectSameForAllThreadCounts(g, 8, 99, 976561, true);
}

TEST(DeriveDeterminism, ParametricContextSensitiveAcrossThreadCounts) {
    std::string axiom = "axiom: ";
    for (int i = 0; i < 80000; ++i) {
        axiom += "A(" + std::to_string(i % 7) + ")";
        if (i % 5 == 0) axiom += "[+B(" + std::to_string(i % 3) + ")A(1)]";
    }
    std::string text = "ignore: +\n" + axiom +
                       "\n"
                       "A(x) < A(y) > A(z) --> A((x+y+z)/3)\n"
                       "B(u) < A(y) --> A(y+u)\n"
                       "A(x) < B(u) --> B(u+x)\n"
                       "A(y) --> A(y*2)\n";
    Grammar g = parseOk(text);
    expectSameForAllThreadCounts(g, 3, 5, 80000 + 16000 * 5, false);
    expectSameForAllThreadCounts(g, 3, 5, 80000 + 16000 * 5, true);
}

TEST(DeriveDeterminism, DecompositionAndHomomorphismAcrossThreadCounts) {
    // Decomposition with a context and random parameters on a string above the parallel
    // threshold, then a two-pass homomorphism with contexts: same bytes, origins included,
    // for every thread count.
    Grammar g = parseOk(
        "axiom: F(1)\n"
        "F(x) --> F(x)[+F(ran(1))]F(x)[-F(x)]G(x)\n"
        "decomposition\n"
        "maximum depth: 2\n"
        "G(x) --> F(x+ran(1))H\n"
        "F(x) < H --> K(x)\n"
        "homomorphism\n"
        "maximum depth: 2\n"
        "K(x) --> L(x*2)M\n"
        "L(x) > F(y) --> N(x+y)\n");
    std::vector<LString> derivedStrings, interpretedStrings;
    for (unsigned threads : {1u, 2u, 8u}) {
        DeriveOptions o = steps(8);
        o.seed = 77;
        o.threads = threads;
        o.provenance = true;
        Result<Derivation> d = Derivation::begin(g, o);
        ASSERT_TRUE(d.ok());
        while (d.value->stepsDone() < d.value->stepsTotal()) ASSERT_TRUE(d.value->step().empty());
        Result<LString> h = d.value->interpreted();
        ASSERT_TRUE(h.ok()) << diagnosticsText(h.diagnostics);
        derivedStrings.push_back(d.value->string());
        interpretedStrings.push_back(std::move(*h.value));
    }
    ASSERT_GT(derivedStrings[0].size(), 200000u);
    for (size_t k = 1; k < derivedStrings.size(); ++k) {
        EXPECT_TRUE(sameBytes(derivedStrings[0], derivedStrings[k])) << "threads run " << k;
        EXPECT_TRUE(sameBytes(interpretedStrings[0], interpretedStrings[k])) << "threads run " << k;
    }
}

// ---------------------------------------------------------------------------------------------
// Errors during derivation
// ---------------------------------------------------------------------------------------------

TEST(DeriveStepErrors, ParameterBecomesNaN) {
    // 0/0 is NaN; the production is on line 5 (comments and blank lines count).
    std::string text =
        "/* a grammar */\n"
        "axiom: A(0)\n"
        "\n"
        "B --> C\n"
        "A(x) --> A(x/0)\n";
    Grammar g = parseOk(text);
    Result<LString> s = derive(g, steps(1));
    ASSERT_FALSE(s.ok());
    ASSERT_EQ(s.diagnostics.size(), 1u);
    const Diagnostic& d = s.diagnostics[0];
    EXPECT_EQ(d.line, 5u);
    EXPECT_NE(d.message.find("step 1"), std::string::npos) << d.message;
    EXPECT_NE(d.message.find("NaN"), std::string::npos) << d.message;
}

TEST(DeriveStepErrors, ParameterBecomesInfinite) {
    Grammar g = parseOk("axiom: A(1)\nA(x) --> A(x/0)\n");
    Result<LString> s = derive(g, steps(1));
    ASSERT_FALSE(s.ok());
    ASSERT_EQ(s.diagnostics.size(), 1u);
    EXPECT_EQ(s.diagnostics[0].line, 2u);
    EXPECT_NE(s.diagnostics[0].message.find("step 1"), std::string::npos);
    EXPECT_NE(s.diagnostics[0].message.find("infinite"), std::string::npos)
        << s.diagnostics[0].message;
}

TEST(DeriveStepErrors, ErrorNamesTheStepAndLeavesTheStringUnchanged) {
    // A(2) -> A(1)B(0.5) -> A(0)B(1)B(0.5) (B is copied); step 3 computes B(1/0) = inf.
    Grammar g = parseOk("axiom: A(2)\nA(x) --> A(x-1)B(1/x)\n");
    Result<Derivation> d = Derivation::begin(g, steps(5));
    ASSERT_TRUE(d.ok());
    EXPECT_TRUE(d.value->step().empty());
    EXPECT_TRUE(d.value->step().empty());
    EXPECT_EQ(toText(d.value->string(), g), "A(0)B(1)B(0.5)");
    std::vector<Diagnostic> e = d.value->step();
    ASSERT_EQ(e.size(), 1u);
    EXPECT_EQ(e[0].line, 2u);
    EXPECT_NE(e[0].message.find("step 3"), std::string::npos) << e[0].message;
    EXPECT_NE(e[0].message.find("infinite"), std::string::npos) << e[0].message;
    EXPECT_EQ(d.value->stepsDone(), 2);
    EXPECT_EQ(toText(d.value->string(), g), "A(0)B(1)B(0.5)");
}

TEST(DeriveStepErrors, NaNInsideAParallelStep) {
    // The error is found in a multi-threaded step too, and names the production's line.
    std::string text = "axiom: " + repeated("A(1)", 70000) + "A(0)\nA(x) --> A(x/x)\n";
    Grammar g = parseOk(text);
    DeriveOptions o = steps(1);
    o.threads = 4;
    Result<LString> s = derive(g, o);
    ASSERT_FALSE(s.ok());
    ASSERT_FALSE(s.diagnostics.empty());
    EXPECT_EQ(s.diagnostics[0].line, 2u);
    EXPECT_NE(s.diagnostics[0].message.find("NaN"), std::string::npos);
}

TEST(DeriveStepErrors, MaxModules) {
    // F -> FF doubles: step 7 would write 128 > 100 modules.
    Grammar g = parseOk("axiom: F\nF --> FF\n");
    DeriveOptions o = steps(10);
    o.maxModules = 100;
    Result<LString> s = derive(g, o);
    ASSERT_FALSE(s.ok());
    ASSERT_EQ(s.diagnostics.size(), 1u);
    EXPECT_NE(s.diagnostics[0].message.find("100"), std::string::npos) << s.diagnostics[0].message;
    EXPECT_NE(s.diagnostics[0].message.find("step 7"), std::string::npos)
        << s.diagnostics[0].message;

    Result<Derivation> d = Derivation::begin(g, o);
    ASSERT_TRUE(d.ok());
    for (int k = 1; k <= 6; ++k) ASSERT_TRUE(d.value->step().empty()) << "step " << k;
    EXPECT_EQ(d.value->string().size(), 64u);
    LString before = d.value->string();
    std::vector<Diagnostic> e = d.value->step();
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("100"), std::string::npos) << e[0].message;
    EXPECT_EQ(d.value->stepsDone(), 6);
    EXPECT_TRUE(sameModules(d.value->string(), before));
}

TEST(DeriveStepErrors, MaxModulesWithConditions) {
    // A conditional production cannot be counted exactly in advance; the limit still holds.
    Grammar g = parseOk("axiom: F(1)\nF(x) : x>0 --> F(x)F(x)\n");
    DeriveOptions o = steps(10);
    o.maxModules = 100;
    Result<Derivation> d = Derivation::begin(g, o);
    ASSERT_TRUE(d.ok());
    for (int k = 1; k <= 6; ++k) ASSERT_TRUE(d.value->step().empty()) << "step " << k;
    LString before = d.value->string();
    std::vector<Diagnostic> e = d.value->step();
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("100"), std::string::npos) << e[0].message;
    EXPECT_NE(e[0].message.find("step 7"), std::string::npos) << e[0].message;
    EXPECT_TRUE(sameModules(d.value->string(), before));
    EXPECT_EQ(d.value->stepsDone(), 6);
}

TEST(DeriveStepErrors, MaxBytes) {
    // F -> FF with a 1 MiB limit: step k writes 2^k modules of 8 bytes (id and offset) next to
    // an input of at least 2^(k-1) * 8 bytes. Step 16 needs 512 KiB + 256 KiB and fits;
    // step 17 needs 1 MiB for its output alone and must fail before allocating.
    Grammar g = parseOk("axiom: F\nF --> FF\n");
    DeriveOptions o = steps(30);
    o.maxBytes = 1u << 20;
    Result<LString> s = derive(g, o);
    ASSERT_FALSE(s.ok());
    ASSERT_EQ(s.diagnostics.size(), 1u);
    EXPECT_NE(s.diagnostics[0].message.find("memory"), std::string::npos)
        << s.diagnostics[0].message;

    Result<Derivation> d = Derivation::begin(g, o);
    ASSERT_TRUE(d.ok());
    std::vector<Diagnostic> e;
    LString before;
    for (int k = 1; k <= 30; ++k) {
        before = d.value->string();
        e = d.value->step();
        if (!e.empty()) break;
    }
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("memory"), std::string::npos) << e[0].message;
    EXPECT_GE(d.value->stepsDone(), 15);
    EXPECT_LE(d.value->stepsDone(), 16);
    EXPECT_NE(e[0].message.find("step " + std::to_string(d.value->stepsDone() + 1)),
              std::string::npos)
        << e[0].message;
    EXPECT_TRUE(sameModules(d.value->string(), before));
    EXPECT_EQ(d.value->string().size(), size_t{1} << d.value->stepsDone());
    EXPECT_LE(d.value->string().bytesUsed(), o.maxBytes);
}

TEST(DeriveStepErrors, FailedStepRestoresGlobals) {
    // StartEach increments i before step 2, which then fails (B(1/0)): i is back to its value
    // after step 1, and the string is the one step 1 made.
    Grammar g = parseOk(
        "Start: { i=0; }\n"
        "StartEach: { i=i+1; }\n"
        "axiom: A(1)\n"
        "A(x) --> A(x-1)B(1/x)\n");
    Result<Derivation> d = Derivation::begin(g, steps(3));
    ASSERT_TRUE(d.ok());
    ASSERT_TRUE(d.value->step().empty());
    EXPECT_EQ(d.value->globals()[0], 1.0);
    std::vector<Diagnostic> e = d.value->step();
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("step 2"), std::string::npos) << e[0].message;
    EXPECT_EQ(d.value->globals()[0], 1.0);
    EXPECT_EQ(toText(d.value->string(), g), "A(0)B(1)");
}

// ---------------------------------------------------------------------------------------------
// Query modules
// ---------------------------------------------------------------------------------------------

TEST(DeriveQuery, HookWritesParametersThatTheNextStepSees) {
    // The hook writes (s, 10 s, 100 s) into ?P after step s. Step 1 sees the axiom's zeros
    // (A(0)), step 2 sees ?P(1,10,100) (A(111)), step 3 sees ?P(2,20,200) (A(222)).
    Grammar g = parseOk(
        "axiom: A(0)?P(0,0,0)\n"
        "A(t) > ?P(x,y,z) --> A(x+y+z)\n");
    int64_t qp = g.symbolId("?P");
    ASSERT_GE(qp, 0);
    std::vector<int> calls;
    DeriveOptions o = steps(3);
    o.queryHook = [&](LString& s, int step) {
        calls.push_back(step);
        for (size_t i = 0; i < s.size(); ++i) {
            if (s.sym[i] != static_cast<uint32_t>(qp)) continue;
            std::span<double> p = s.paramsOf(i);
            ASSERT_EQ(p.size(), 3u);
            p[0] = step;
            p[1] = 10.0 * step;
            p[2] = 100.0 * step;
        }
    };
    Result<Derivation> d = Derivation::begin(g, o);
    ASSERT_TRUE(d.ok());
    std::vector<std::string> texts;
    for (int k = 1; k <= 3; ++k) {
        ASSERT_TRUE(d.value->step().empty());
        texts.push_back(toText(d.value->string(), g));
    }
    EXPECT_EQ(texts[0], "A(0)?P(1,10,100)");
    EXPECT_EQ(texts[1], "A(111)?P(2,20,200)");
    EXPECT_EQ(texts[2], "A(222)?P(3,30,300)");
    // Called after every step with its number (and possibly once for the axiom, as step 0).
    std::vector<int> afterSteps;
    for (int c : calls)
        if (c != 0) afterSteps.push_back(c);
    EXPECT_EQ(afterSteps, (std::vector<int>{1, 2, 3}));
    if (!calls.empty() && calls[0] == 0) {
        EXPECT_EQ(calls.size(), 4u);
    }
}

TEST(DeriveQuery, HookSeesTheStringAfterDecompositionAndCut) {
    Grammar g = parseOk(
        "axiom: A\n"
        "A --> B%C\n"
        "decomposition\n"
        "B --> ?P(0,0,0)\n");
    std::string seen;
    DeriveOptions o = steps(1);
    o.queryHook = [&](LString& s, int step) {
        if (step == 1) seen = toText(s, g);
    };
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(seen, "?P(0,0,0)");
}

}  // namespace
}  // namespace sylva::lsys
