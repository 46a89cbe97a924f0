// String-expansion tests against "The Algorithmic Beauty of Plants" (ABOP, Prusinkiewicz and
// Lindenmayer 1990), reading the grammars of examples/abop/.
//
// Every expected value here is derived independently of the implementation: strings printed
// in the book or worked by hand, closed forms for module counts (derived in the comments), and
// two small reference rewriters on std::string (one character per module) that share no code
// with lsystem/: a naive D0L substitution and a naive context-sensitive rewriter following the
// branch rules of ABOP section 1.8.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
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

// ---------------------------------------------------------------------------------------------
// Helpers over the library
// ---------------------------------------------------------------------------------------------

std::filesystem::path examplePath(const std::string& name) {
    return std::filesystem::path(SYLVA_EXAMPLES_DIR) / "abop" / name;
}

std::string diagnosticsText(const std::vector<Diagnostic>& diagnostics) {
    std::string out;
    for (const Diagnostic& d : diagnostics) out += formatDiagnostic(d) + "\n";
    return out;
}

DeriveOptions withSteps(int steps) {
    DeriveOptions options;
    options.steps = steps;
    return options;
}

/// The text of the string after `steps` steps, or "error: ..." so that a failed derivation
/// shows up in the failing comparison.
std::string derivedText(const Grammar& g, int steps) {
    Result<LString> s = derive(g, withSteps(steps));
    if (!s.ok()) return "error: " + diagnosticsText(s.diagnostics);
    return toText(*s.value, g);
}

const std::string& nameOf(const Grammar& g, const LString& s, size_t i) {
    return g.symbols.at(s.sym[i]);
}

std::map<std::string, uint64_t> symbolCounts(const LString& s, const Grammar& g) {
    std::map<std::string, uint64_t> counts;
    for (size_t i = 0; i < s.size(); ++i) ++counts[nameOf(g, s, i)];
    return counts;
}

/// Checks the per-symbol counts of `s`: every symbol in `expected` has its count (0 allowed)
/// and no other symbol occurs.
void expectCounts(const LString& s, const Grammar& g,
                  const std::map<std::string, uint64_t>& expected) {
    std::map<std::string, uint64_t> got = symbolCounts(s, g);
    uint64_t total = 0;
    for (const auto& [name, count] : expected) {
        total += count;
        EXPECT_EQ(got.count(name) ? got[name] : 0, count) << "count of " << name;
    }
    for (const auto& [name, count] : got) {
        EXPECT_TRUE(expected.count(name)) << "unexpected symbol " << name << " (" << count << ")";
    }
    EXPECT_EQ(s.size(), total) << "string length";
}

uint64_t ipow(uint64_t base, int exponent) {
    uint64_t r = 1;
    for (int i = 0; i < exponent; ++i) r *= base;
    return r;
}

/// |got - want| <= tol * max(1, |want|): absolute below 1, relative above.
void expectClose(double got, double want, double tol, const std::string& what) {
    EXPECT_LE(std::abs(got - want), tol * std::max(1.0, std::abs(want)))
        << what << ": got " << got << ", want " << want;
}

/// Symbol nesting depth of module i (number of unclosed `[` before it).
std::vector<int> depths(const LString& s) {
    std::vector<int> d(s.size());
    int depth = 0;
    for (size_t i = 0; i < s.size(); ++i) {
        if (s.sym[i] == kSymPop) --depth;
        d[i] = depth;
        if (s.sym[i] == kSymPush) ++depth;
    }
    return d;
}

#define SYLVA_LOAD_EXAMPLE(var, file)                                          \
    Result<Grammar> var##Result = parseGrammarFile(examplePath(file));         \
    ASSERT_TRUE(var##Result.ok()) << diagnosticsText(var##Result.diagnostics); \
    const Grammar& var = *var##Result.value

#define SYLVA_DERIVE(var, grammar, options)                                    \
    Result<LString> var##Result = derive(grammar, options);                    \
    ASSERT_TRUE(var##Result.ok()) << diagnosticsText(var##Result.diagnostics); \
    const LString& var = *var##Result.value

// ---------------------------------------------------------------------------------------------
// Reference rewriters on std::string (one character per module), independent of lsystem/
// ---------------------------------------------------------------------------------------------

/// One parallel step of a D0L-system: every character with a rule is replaced by its
/// successor, every other character is copied.
std::string refRewrite(const std::string& s, const std::map<char, std::string>& rules) {
    std::string out;
    for (char c : s) {
        auto it = rules.find(c);
        if (it == rules.end()) {
            out += c;
        } else {
            out += it->second;
        }
    }
    return out;
}

std::string refRewrite(std::string s, const std::map<char, std::string>& rules, int steps) {
    for (int i = 0; i < steps; ++i) s = refRewrite(s, rules);
    return s;
}

/// A context-sensitive production `left < pred > right --> succ` on single characters.
struct RefContextRule {
    char left;
    char pred;
    char right;
    std::string succ;
};

/// ABOP section 1.8: the left context is found by walking back from module i, skipping
/// ignored symbols and whole bracketed branches `[...]` (met as a `]`), and stepping out of
/// the current branch at a `[` (so a branch's first module sees its parent). 0 when none.
char refLeftContext(const std::string& s, size_t i, const std::string& ignore) {
    size_t j = i;
    while (j > 0) {
        --j;
        char c = s[j];
        if (c == ']') {
            int level = 1;
            while (level > 0 && j > 0) {
                --j;
                if (s[j] == ']') ++level;
                if (s[j] == '[') --level;
            }
            continue;  // j is at the matching '['; keep walking left of it
        }
        if (c == '[') continue;
        if (ignore.find(c) != std::string::npos) continue;
        return c;
    }
    return 0;
}

/// The right context: walk forward skipping ignored symbols and whole branches `[...]`; the
/// end of the current branch `]` (or of the string) means there is none.
char refRightContext(const std::string& s, size_t i, const std::string& ignore) {
    for (size_t j = i + 1; j < s.size(); ++j) {
        char c = s[j];
        if (c == '[') {
            int level = 1;
            while (level > 0 && j + 1 < s.size()) {
                ++j;
                if (s[j] == '[') ++level;
                if (s[j] == ']') --level;
            }
            continue;
        }
        if (c == ']') return 0;
        if (ignore.find(c) != std::string::npos) continue;
        return c;
    }
    return 0;
}

/// One step of a context-sensitive L-system: each character takes the first rule whose
/// predecessor and contexts match (a context of 0 in a rule means "no context required");
/// characters without a matching rule are copied.
std::string refContextRewrite(const std::string& s, const std::vector<RefContextRule>& rules,
                              const std::string& ignore) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        const RefContextRule* chosen = nullptr;
        for (const RefContextRule& r : rules) {
            if (r.pred != s[i]) continue;
            if (r.left != 0 && refLeftContext(s, i, ignore) != r.left) continue;
            if (r.right != 0 && refRightContext(s, i, ignore) != r.right) continue;
            chosen = &r;
            break;
        }
        if (chosen) {
            out += chosen->succ;
        } else {
            out += s[i];
        }
    }
    return out;
}

// The reference rewriters must themselves be right: check them on the examples ABOP works out.
TEST(Abop, ReferenceRewritersReproduceBookExamples) {
    // Section 1.2: b, a, ab, aba, abaab, abaababa.
    std::string s = "b";
    std::vector<std::string> seen;
    for (int i = 0; i < 6; ++i) {
        seen.push_back(s);
        s = refRewrite(s, {{'a', "ab"}, {'b', "a"}});
    }
    EXPECT_EQ(seen, (std::vector<std::string>{"b", "a", "ab", "aba", "abaab", "abaababa"}));
    // Section 1.8 (p. 32): in ABC[DE][SG[HI[JK]L]MNO], S has left context C (stepping out of
    // its branch and over the sibling branch [DE]) and right context G; the G has right
    // context M (over the branch [HI[JK]L]); the O has no right context (end of branch).
    const std::string t = "ABC[DE][SG[HI[JK]L]MNO]";
    EXPECT_EQ(refLeftContext(t, t.find('S'), ""), 'C');
    EXPECT_EQ(refRightContext(t, t.find('S'), ""), 'G');
    EXPECT_EQ(refRightContext(t, t.find('G'), ""), 'M');
    EXPECT_EQ(refRightContext(t, t.find('O'), ""), 0);
    EXPECT_EQ(refLeftContext(t, t.find('H'), ""), 'G');
    EXPECT_EQ(refLeftContext(t, t.find('M'), ""), 'G');
    EXPECT_EQ(refLeftContext(t, t.find('A'), ""), 0);
    EXPECT_EQ(refLeftContext(t, t.find('E'), "D"), 'C');
}

// ---------------------------------------------------------------------------------------------
// Section 1.2: Anabaena catenula
// ---------------------------------------------------------------------------------------------

TEST(Abop, AlgaeFirstFiveStepsMatchBook) {
    SYLVA_LOAD_EXAMPLE(g, "algae.lsys");
    EXPECT_EQ(g.derivationLength, 5);
    Result<std::vector<LString>> all = deriveAllSteps(g);
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    // ABOP p. 4: b, a, ab, aba, abaab, abaababa (written here in upper case).
    const std::vector<std::string> book = {"B", "A", "AB", "ABA", "ABAAB", "ABAABABA"};
    ASSERT_EQ(all.value->size(), book.size());
    for (size_t i = 0; i < book.size(); ++i) {
        EXPECT_EQ(toText((*all.value)[i], g), book[i]) << "step " << i;
    }
}

TEST(Abop, AlgaeLengthsAreFibonacciNumbers) {
    SYLVA_LOAD_EXAMPLE(g, "algae.lsys");
    // #A(n+1) = #A(n) + #B(n), #B(n+1) = #A(n), #A(0) = 0, #B(0) = 1, so #A(n) = Fib(n),
    // #B(n) = Fib(n-1) (Fib(-1) = 1) and |w_n| = Fib(n+1), with Fib(0) = 0, Fib(1) = 1.
    const int n = 25;
    Result<std::vector<LString>> all = deriveAllSteps(g, withSteps(n));
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    ASSERT_EQ(all.value->size(), static_cast<size_t>(n + 1));
    uint64_t fibPrev = 0, fib = 1;  // Fib(0), Fib(1)
    for (int i = 0; i <= n; ++i) {
        const LString& s = (*all.value)[i];
        EXPECT_EQ(s.size(), fib) << "step " << i;  // Fib(i+1)
        std::map<std::string, uint64_t> c = symbolCounts(s, g);
        EXPECT_EQ(c["A"], fibPrev) << "step " << i;        // Fib(i)
        EXPECT_EQ(c["B"], fib - fibPrev) << "step " << i;  // Fib(i-1)
        uint64_t next = fib + fibPrev;
        fibPrev = fib;
        fib = next;
    }
    EXPECT_EQ((*all.value)[n].size(), 121393u);  // Fib(26)
}

// ---------------------------------------------------------------------------------------------
// Figure 1.9: Koch-curve variants, axiom F-F-F-F, delta = 90
// ---------------------------------------------------------------------------------------------

struct KochCase {
    const char* file;
    int n;
    const char* production;  // successor of F
};

const KochCase kKoch[] = {
    {"fig1_9a.lsys", 4, "FF-F-F-F-F-F+F"}, {"fig1_9b.lsys", 4, "FF-F-F-F-FF"},
    {"fig1_9c.lsys", 3, "FF-F+F-F-FF"},    {"fig1_9d.lsys", 4, "FF-F--F-F"},
    {"fig1_9e.lsys", 5, "F-FF--F-F"},      {"fig1_9f.lsys", 4, "F-F+F-F-F"},
};

TEST(Abop, Fig1_9FirstStepReplacesEachFOfTheAxiom) {
    for (const KochCase& k : kKoch) {
        SCOPED_TRACE(k.file);
        SYLVA_LOAD_EXAMPLE(g, k.file);
        EXPECT_EQ(g.derivationLength, k.n);
        ASSERT_TRUE(g.turtle.angleIncrement.has_value());
        EXPECT_EQ(*g.turtle.angleIncrement, 90.0);
        EXPECT_EQ(derivedText(g, 0), "F-F-F-F");
        const std::string p = k.production;
        EXPECT_EQ(derivedText(g, 1), p + "-" + p + "-" + p + "-" + p);
    }
}

TEST(Abop, Fig1_9CountsMatchClosedForm) {
    // The production F -> s has f F's, p +'s and m -'s; turn symbols have no production and
    // are copied. From the axiom F-F-F-F (4 F, 3 -):
    //   #F(n) = 4 f^n
    //   #+(n) = #+(n-1) + p #F(n-1)         = 4p (f^n - 1) / (f - 1)
    //   #-(n) = #-(n-1) + m #F(n-1)  = 3 + 4m (f^n - 1) / (f - 1)
    for (const KochCase& k : kKoch) {
        SCOPED_TRACE(k.file);
        SYLVA_LOAD_EXAMPLE(g, k.file);
        const std::string prod = k.production;
        const uint64_t f = std::count(prod.begin(), prod.end(), 'F');
        const uint64_t p = std::count(prod.begin(), prod.end(), '+');
        const uint64_t m = std::count(prod.begin(), prod.end(), '-');
        const uint64_t geometric = (ipow(f, k.n) - 1) / (f - 1);
        SYLVA_DERIVE(s, g, DeriveOptions{});  // the file's own n
        expectCounts(
            s, g,
            {{"F", 4 * ipow(f, k.n)}, {"+", 4 * p * geometric}, {"-", 3 + 4 * m * geometric}});
        // And the whole string agrees with naive substitution.
        EXPECT_EQ(toText(s, g), refRewrite("F-F-F-F", {{'F', prod}}, k.n));
    }
}

// ---------------------------------------------------------------------------------------------
// Figure 1.24: bracketed 0L-systems
// ---------------------------------------------------------------------------------------------

/// Loads a Figure 1.24 grammar and checks its n, delta, the exact strings for n=1 (given) and
/// n=2 (from the reference rewriter), and the full string against the reference rewriter.
void checkFig1_24Strings(const char* file, int n, double delta, const std::string& axiom,
                         const std::map<char, std::string>& rules, const std::string& step1) {
    SCOPED_TRACE(file);
    Result<Grammar> r = parseGrammarFile(examplePath(file));
    ASSERT_TRUE(r.ok()) << diagnosticsText(r.diagnostics);
    const Grammar& g = *r.value;
    EXPECT_EQ(g.derivationLength, n);
    ASSERT_TRUE(g.turtle.angleIncrement.has_value());
    EXPECT_EQ(*g.turtle.angleIncrement, delta);
    EXPECT_EQ(derivedText(g, 0), axiom);
    EXPECT_EQ(refRewrite(axiom, rules, 1), step1);  // the hand-written step agrees
    EXPECT_EQ(derivedText(g, 1), step1);
    EXPECT_EQ(derivedText(g, 2), refRewrite(axiom, rules, 2));
    EXPECT_EQ(derivedText(g, n), refRewrite(axiom, rules, n));
}

TEST(Abop, Fig1_24aStringsMatchReference) {
    checkFig1_24Strings("fig1_24a.lsys", 5, 25.7, "F", {{'F', "F[+F]F[-F]F"}}, "F[+F]F[-F]F");
    // n=2 written out: each F of F[+F]F[-F]F replaced.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24a.lsys");
    EXPECT_EQ(derivedText(g, 2), "F[+F]F[-F]F[+F[+F]F[-F]F]F[+F]F[-F]F[-F[+F]F[-F]F]F[+F]F[-F]F");
}

TEST(Abop, Fig1_24aCountsMatchClosedForm) {
    // F -> F[+F]F[-F]F: 5 F, 2 [, 2 ], 1 +, 1 - per F; axiom F.
    //   #F(n) = 5^n;  #[(n) = #](n) = 2 (5^n - 1)/4;  #+(n) = #-(n) = (5^n - 1)/4.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24a.lsys");
    SYLVA_DERIVE(s, g, DeriveOptions{});
    const uint64_t q = (ipow(5, 5) - 1) / 4;  // 781
    expectCounts(s, g, {{"F", 3125}, {"[", 2 * q}, {"]", 2 * q}, {"+", q}, {"-", q}});
    EXPECT_EQ(s.size(), 7811u);
}

TEST(Abop, Fig1_24bStringsMatchReference) {
    checkFig1_24Strings("fig1_24b.lsys", 5, 20, "F", {{'F', "F[+F]F[-F][F]"}}, "F[+F]F[-F][F]");
}

TEST(Abop, Fig1_24bCountsMatchClosedForm) {
    // F -> F[+F]F[-F][F]: 5 F, 3 [, 3 ], 1 +, 1 - per F.
    //   #F(n) = 5^n;  #[(n) = 3 (5^n - 1)/4;  #+(n) = #-(n) = (5^n - 1)/4.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24b.lsys");
    SYLVA_DERIVE(s, g, DeriveOptions{});
    const uint64_t q = (ipow(5, 5) - 1) / 4;
    expectCounts(s, g, {{"F", 3125}, {"[", 3 * q}, {"]", 3 * q}, {"+", q}, {"-", q}});
    EXPECT_EQ(s.size(), 3125u + 8 * q);
}

TEST(Abop, Fig1_24cStringsMatchReference) {
    checkFig1_24Strings("fig1_24c.lsys", 4, 22.5, "F", {{'F', "FF-[-F+F+F]+[+F-F-F]"}},
                        "FF-[-F+F+F]+[+F-F-F]");
}

TEST(Abop, Fig1_24cCountsMatchClosedForm) {
    // F -> FF-[-F+F+F]+[+F-F-F]: 8 F, 2 [, 2 ], 4 +, 4 - per F.
    //   #F(n) = 8^n;  #[(n) = 2 (8^n - 1)/7;  #+(n) = #-(n) = 4 (8^n - 1)/7.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24c.lsys");
    SYLVA_DERIVE(s, g, DeriveOptions{});
    const uint64_t q = (ipow(8, 4) - 1) / 7;  // 585
    expectCounts(s, g, {{"F", 4096}, {"[", 2 * q}, {"]", 2 * q}, {"+", 4 * q}, {"-", 4 * q}});
    EXPECT_EQ(s.size(), 4096u + 12 * q);
}

TEST(Abop, Fig1_24cCountsAtLargeNMatchClosedFormAtAnyThreadCount) {
    // n=6: 8^6 = 262144 F's and 12 (8^6 - 1)/7 = 449388 other modules, enough for the
    // derivation to be split across threads; the closed form holds whatever the split.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24c.lsys");
    const uint64_t q = (ipow(8, 6) - 1) / 7;
    for (unsigned threads : {1u, 2u, 5u}) {
        SCOPED_TRACE(threads);
        DeriveOptions options = withSteps(6);
        options.threads = threads;
        SYLVA_DERIVE(s, g, options);
        expectCounts(s, g,
                     {{"F", ipow(8, 6)}, {"[", 2 * q}, {"]", 2 * q}, {"+", 4 * q}, {"-", 4 * q}});
        EXPECT_TRUE(toText(s, g) == refRewrite("F", {{'F', "FF-[-F+F+F]+[+F-F-F]"}}, 6))
            << "the string differs from naive substitution";
    }
}

TEST(Abop, Fig1_24dStringsMatchReference) {
    checkFig1_24Strings("fig1_24d.lsys", 7, 20, "X", {{'X', "F[+X]F[-X]+X"}, {'F', "FF"}},
                        "F[+X]F[-X]+X");
    SYLVA_LOAD_EXAMPLE(g, "fig1_24d.lsys");
    EXPECT_EQ(derivedText(g, 2), "FF[+F[+X]F[-X]+X]FF[-F[+X]F[-X]+X]+F[+X]F[-X]+X");
}

TEST(Abop, Fig1_24dCountsMatchClosedForm) {
    // X -> F[+X]F[-X]+X (3 X, 2 F, 2 [, 2 ], 2 +, 1 -), F -> FF; axiom X.
    //   #X(n) = 3^n
    //   #F(n+1) = 2 #F(n) + 2 #X(n), #F(0) = 0  =>  #F(n) = 2 (3^n - 2^n)
    //     (check: 2(3^(n+1) - 2^(n+1)) = 6*3^n - 4*2^n = 2*2(3^n - 2^n) + 2*3^n)
    //   #[(n) = 2 (3^n - 1)/2 = 3^n - 1;  #+(n) = 3^n - 1;  #-(n) = (3^n - 1)/2.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24d.lsys");
    SYLVA_DERIVE(s, g, DeriveOptions{});
    const uint64_t x = ipow(3, 7);  // 2187
    expectCounts(s, g,
                 {{"X", x},
                  {"F", 2 * (x - ipow(2, 7))},
                  {"[", x - 1},
                  {"]", x - 1},
                  {"+", x - 1},
                  {"-", (x - 1) / 2}});
}

TEST(Abop, Fig1_24eStringsMatchReference) {
    checkFig1_24Strings("fig1_24e.lsys", 7, 25.7, "X", {{'X', "F[+X][-X]FX"}, {'F', "FF"}},
                        "F[+X][-X]FX");
}

TEST(Abop, Fig1_24eCountsMatchClosedForm) {
    // X -> F[+X][-X]FX (3 X, 2 F, 2 [, 2 ], 1 +, 1 -), F -> FF; axiom X.
    //   #X(n) = 3^n;  #F(n) = 2 (3^n - 2^n) (same recurrence as 1.24d);
    //   #[(n) = 3^n - 1;  #+(n) = #-(n) = (3^n - 1)/2.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24e.lsys");
    SYLVA_DERIVE(s, g, DeriveOptions{});
    const uint64_t x = ipow(3, 7);
    expectCounts(s, g,
                 {{"X", x},
                  {"F", 2 * (x - ipow(2, 7))},
                  {"[", x - 1},
                  {"]", x - 1},
                  {"+", (x - 1) / 2},
                  {"-", (x - 1) / 2}});
}

TEST(Abop, Fig1_24fStringsMatchReference) {
    checkFig1_24Strings("fig1_24f.lsys", 5, 22.5, "X", {{'X', "F-[[X]+X]+F[+FX]-X"}, {'F', "FF"}},
                        "F-[[X]+X]+F[+FX]-X");
}

TEST(Abop, Fig1_24fCountsMatchClosedForm) {
    // X -> F-[[X]+X]+F[+FX]-X (4 X, 3 F, 3 [, 3 ], 3 +, 2 -), F -> FF; axiom X.
    //   #X(n) = 4^n
    //   #F(n+1) = 2 #F(n) + 3 #X(n), #F(0) = 0  =>  #F(n) = (3/2)(4^n - 2^n)
    //     (particular solution A 4^n with 4A = 2A + 3, A = 3/2; homogeneous B 2^n, B = -3/2)
    //   #[(n) = 3 (4^n - 1)/3 = 4^n - 1;  #+(n) = 4^n - 1;  #-(n) = 2 (4^n - 1)/3.
    SYLVA_LOAD_EXAMPLE(g, "fig1_24f.lsys");
    SYLVA_DERIVE(s, g, DeriveOptions{});
    const uint64_t x = ipow(4, 5);  // 1024
    expectCounts(s, g,
                 {{"X", x},
                  {"F", 3 * (x - ipow(2, 5)) / 2},
                  {"[", x - 1},
                  {"]", x - 1},
                  {"+", x - 1},
                  {"-", 2 * (x - 1) / 3}});
}

// ---------------------------------------------------------------------------------------------
// Figure 1.27: stochastic branching, F -> F[+F]F[-F]F : 33 | F[+F]F : 33 | F[-F]F : 34
// ---------------------------------------------------------------------------------------------

const std::string kStochastic[3] = {"F[+F]F[-F]F", "F[+F]F", "F[-F]F"};
const double kStochasticP[3] = {0.33, 0.33, 0.34};

void expectWithinThreeSigma(uint64_t count, uint64_t total, double p, const std::string& what) {
    const double mean = static_cast<double>(total) * p;
    const double sd = std::sqrt(static_cast<double>(total) * p * (1 - p));
    EXPECT_LE(std::abs(static_cast<double>(count) - mean), 3 * sd)
        << what << ": " << count << " of " << total << ", expected " << mean << " +- " << 3 * sd;
}

TEST(Abop, Fig1_27GrammarHasSeedAndThreeWeightedProductions) {
    SYLVA_LOAD_EXAMPLE(g, "fig1_27.lsys");
    ASSERT_TRUE(g.seed.has_value());
    EXPECT_EQ(*g.seed, 1u);
    EXPECT_EQ(g.derivationLength, 5);
    ASSERT_EQ(g.productions.productions.size(), 3u);
    // Weights 33, 33, 34 (stored as given or normalised: compare the normalised values).
    double sum = 0;
    for (const Production& p : g.productions.productions) sum += p.probability;
    ASSERT_GT(sum, 0);
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(g.productions.productions[k].probability / sum, kStochasticP[k], 1e-12);
    }
}

TEST(Abop, Fig1_27FirstStepFrequenciesMatchProbabilities) {
    // One step from the axiom F under 200 seeds: each result is one of the three successors.
    SYLVA_LOAD_EXAMPLE(g, "fig1_27.lsys");
    const uint64_t seeds = 200;
    uint64_t counts[3] = {0, 0, 0};
    for (uint64_t seed = 1; seed <= seeds; ++seed) {
        DeriveOptions options = withSteps(1);
        options.seed = seed;
        SYLVA_DERIVE(s, g, options);
        const std::string text = toText(s, g);
        const auto* it = std::find(std::begin(kStochastic), std::end(kStochastic), text);
        ASSERT_NE(it, std::end(kStochastic)) << "seed " << seed << ": " << text;
        ++counts[it - std::begin(kStochastic)];
    }
    for (int k = 0; k < 3; ++k) {
        expectWithinThreeSigma(counts[k], seeds, kStochasticP[k], kStochastic[k]);
    }
}

TEST(Abop, Fig1_27ProvenanceFrequenciesMatchProbabilities) {
    // Four steps under 200 seeds with provenance: every F rewritten in any step is identified
    // by the run of new modules whose origin is that F; the successors taken are counted.
    // Conditionally on the past each choice is an independent draw, so each count is within
    // three binomial standard deviations of N p.
    SYLVA_LOAD_EXAMPLE(g, "fig1_27.lsys");
    const int64_t fId = g.symbolId("F");
    ASSERT_GE(fId, 0);
    uint64_t counts[3] = {0, 0, 0};
    uint64_t total = 0;
    for (uint64_t seed = 1; seed <= 200; ++seed) {
        DeriveOptions options = withSteps(4);
        options.seed = seed;
        options.provenance = true;
        Result<std::vector<LString>> all = deriveAllSteps(g, options);
        ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
        ASSERT_EQ(all.value->size(), 5u);
        for (size_t step = 1; step < all.value->size(); ++step) {
            const LString& prev = (*all.value)[step - 1];
            const LString& cur = (*all.value)[step];
            ASSERT_EQ(cur.origin.size(), cur.size()) << "seed " << seed << " step " << step;
            uint64_t rewrittenF = 0;
            size_t i = 0;
            while (i < cur.size()) {
                const uint32_t o = cur.origin[i];
                ASSERT_LT(o, prev.size());
                size_t j = i;
                while (j < cur.size() && cur.origin[j] == o) ++j;
                std::string run;
                appendText(run, cur, i, j, g);
                if (prev.sym[o] == static_cast<uint32_t>(fId)) {
                    const auto* it = std::find(std::begin(kStochastic), std::end(kStochastic), run);
                    ASSERT_NE(it, std::end(kStochastic)) << "seed " << seed << ": " << run;
                    ++counts[it - std::begin(kStochastic)];
                    ++total;
                    ++rewrittenF;
                } else {
                    // Modules without a production are copied: one module, same symbol.
                    ASSERT_EQ(j - i, 1u) << run;
                    ASSERT_EQ(cur.sym[i], prev.sym[o]);
                }
                i = j;
            }
            EXPECT_EQ(rewrittenF, symbolCounts(prev, g)["F"]) << "seed " << seed;
        }
    }
    EXPECT_GT(total, 5000u);
    for (int k = 0; k < 3; ++k) {
        expectWithinThreeSigma(counts[k], total, kStochasticP[k], kStochastic[k]);
    }
}

TEST(Abop, Fig1_27SameSeedGivesSameString) {
    SYLVA_LOAD_EXAMPLE(g, "fig1_27.lsys");
    for (uint64_t seed : {1u, 7u, 123456789u}) {
        DeriveOptions options;
        options.seed = seed;
        SYLVA_DERIVE(a, g, options);
        SYLVA_DERIVE(b, g, options);
        EXPECT_TRUE(sameModules(a, b)) << "seed " << seed;
        EXPECT_EQ(toText(a, g), toText(b, g));
    }
    // The grammar's own seed (1) is used when none is given.
    SYLVA_DERIVE(byFile, g, DeriveOptions{});
    DeriveOptions one;
    one.seed = 1;
    SYLVA_DERIVE(bySeed1, g, one);
    EXPECT_EQ(toText(byFile, g), toText(bySeed1, g));
}

TEST(Abop, Fig1_27SameStringAtAnyThreadCount) {
    // Design: random streams are keyed by (seed, step, index), so the thread count cannot
    // change the result. n=9 gives a string of several hundred thousand modules, large enough
    // for the work to be split.
    SYLVA_LOAD_EXAMPLE(g, "fig1_27.lsys");
    DeriveOptions options = withSteps(9);
    options.provenance = true;
    options.threads = 1;
    SYLVA_DERIVE(one, g, options);
    EXPECT_GT(one.size(), 100000u);
    for (unsigned threads : {2u, 3u, 8u}) {
        options.threads = threads;
        SYLVA_DERIVE(many, g, options);
        EXPECT_TRUE(sameModules(one, many)) << threads << " threads";
        EXPECT_TRUE(one.origin == many.origin) << threads << " threads";
    }
}

TEST(Abop, Fig1_27DifferentSeedsGiveDifferentStrings) {
    // At n=5 a string is fixed by 1 + ~4 + ~13 + ~49 + ~180 independent three-way choices;
    // two seeds agreeing on all of them is practically impossible.
    SYLVA_LOAD_EXAMPLE(g, "fig1_27.lsys");
    std::set<std::string> texts;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
        DeriveOptions options;
        options.seed = seed;
        SYLVA_DERIVE(s, g, options);
        texts.insert(toText(s, g));
    }
    EXPECT_EQ(texts.size(), 10u);
}

// ---------------------------------------------------------------------------------------------
// Figure 1.31: context-sensitive plants of Hogeweg and Hesper, ignore: + - F
// ---------------------------------------------------------------------------------------------

struct HogewegCase {
    const char* file;
    int n;
    double delta;
    const char* axiom;
    const char* succ[8];  // successors of 0<0>0, 0<0>1, 0<1>0, 0<1>1, 1<0>0, 1<0>1, 1<1>0, 1<1>1
};

const HogewegCase kHogeweg[] = {
    {"fig1_31a.lsys", 30, 22.5, "F1F1F1", {"0", "1[+F1F1]", "1", "1", "0", "1F1", "0", "0"}},
    {"fig1_31b.lsys", 30, 22.5, "F1F1F1", {"1", "1[-F1F1]", "1", "1", "0", "1F1", "1", "0"}},
    {"fig1_31c.lsys", 26, 25.75, "F1F1F1", {"0", "1", "0", "1[+F1F1]", "0", "1F1", "0", "0"}},
    {"fig1_31d.lsys", 24, 25.75, "F0F1F1", {"1", "0", "0", "1F1", "1", "1[+F1F1]", "1", "0"}},
    {"fig1_31e.lsys", 26, 22.5, "F1F1F1", {"0", "1[-F1F1]", "1", "1", "0", "1F1", "1", "0"}},
};

std::vector<RefContextRule> hogewegRules(const HogewegCase& h) {
    std::vector<RefContextRule> rules;
    for (int k = 0; k < 8; ++k) {
        const char left = (k & 4) ? '1' : '0';
        const char pred = (k & 2) ? '1' : '0';
        const char right = (k & 1) ? '1' : '0';
        rules.push_back({left, pred, right, h.succ[k]});
    }
    rules.push_back({0, '+', 0, "-"});
    rules.push_back({0, '-', 0, "+"});
    return rules;
}

TEST(Abop, Fig1_31aFirstFiveStepsMatchHandDerivation) {
    // Worked by hand from the productions, F, + and - being invisible to contexts:
    //  1: F1F1F1: the outer 1's lack a left or right context and stay; 1<1>1 -> 0.
    //  2: F1F0F1: 1<0>1 -> 1F1.
    //  3: F1F1F1F1: both inner 1's are 1<1>1 -> 0.
    //  4: F1F0F0F1: 1<0>0 -> 0, 0<0>1 -> 1[+F1F1].
    //  5: F1F0F1[+F1F1]F1: 1<0>1 -> 1F1; the 1 before the branch has right context the last
    //     1 (the branch is skipped): 0<1>1 -> 1; the branch's first 1 has left context the
    //     1 before the branch (stepping out at [) and right context 1: 1<1>1 -> 0; the
    //     branch's last 1 has no right context (]) and stays; + -> -; the last 1 has no right
    //     context and stays.
    SYLVA_LOAD_EXAMPLE(g, "fig1_31a.lsys");
    Result<std::vector<LString>> all = deriveAllSteps(g, withSteps(5));
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    const std::vector<std::string> hand = {"F1F1F1",   "F1F0F1",          "F1F1F1F1",
                                           "F1F0F0F1", "F1F0F1[+F1F1]F1", "F1F1F1F1[-F0F1]F1"};
    ASSERT_EQ(all.value->size(), hand.size());
    for (size_t i = 0; i < hand.size(); ++i) {
        EXPECT_EQ(toText((*all.value)[i], g), hand[i]) << "step " << i;
    }
    // The reference rewriter agrees with the hand derivation.
    std::string s = hand[0];
    for (size_t i = 1; i < hand.size(); ++i) {
        s = refContextRewrite(s, hogewegRules(kHogeweg[0]), "+-F");
        EXPECT_EQ(s, hand[i]) << "reference, step " << i;
    }
}

TEST(Abop, Fig1_31dFirstStepsMatchHandDerivation) {
    // Axiom F0F1F1 (d):
    //  1: the 0 has no left context, stays; 0<1>1 -> 1F1; the last 1 has no right context.
    //     => F0F1F1F1
    //  2: 0 stays; 0<1>1 -> 1F1; 1<1>1 -> 0; last 1 stays  => F0F1F1F0F1
    //  3: 0 stays; 0<1>1 -> 1F1; 1<1>0 -> 1; 1<0>1 -> 1[+F1F1]; last stays
    //     => F0F1F1F1F1[+F1F1]F1
    SYLVA_LOAD_EXAMPLE(g, "fig1_31d.lsys");
    EXPECT_EQ(derivedText(g, 1), "F0F1F1F1");
    EXPECT_EQ(derivedText(g, 2), "F0F1F1F0F1");
    EXPECT_EQ(derivedText(g, 3), "F0F1F1F1F1[+F1F1]F1");
}

TEST(Abop, Fig1_31AllStepsMatchContextSensitiveReference) {
    for (const HogewegCase& h : kHogeweg) {
        SCOPED_TRACE(h.file);
        SYLVA_LOAD_EXAMPLE(g, h.file);
        EXPECT_EQ(g.derivationLength, h.n);
        ASSERT_TRUE(g.turtle.angleIncrement.has_value());
        EXPECT_EQ(*g.turtle.angleIncrement, h.delta);
        Result<std::vector<LString>> all = deriveAllSteps(g);
        ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
        ASSERT_EQ(all.value->size(), static_cast<size_t>(h.n + 1));
        const std::vector<RefContextRule> rules = hogewegRules(h);
        std::string ref = h.axiom;
        for (int step = 0; step <= h.n; ++step) {
            ASSERT_EQ(toText((*all.value)[step], g), ref) << "step " << step;
            ref = refContextRewrite(ref, rules, "+-F");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Section 1.10.2: a parametric 0L-system
// ---------------------------------------------------------------------------------------------

TEST(Abop, Param1_10_2SequenceMatchesBook) {
    // ABOP p. 43 prints B(2)A(4,4) => B(1)B(4)A(1,0) => B(0)B(3)A(2,1) => CB(2)A(4,3)
    // => CB(1)A(8,7) => CB(0)B(8)A(1.143,0). Worked by hand: A(4,4) has y>3 and gives
    // B(4)A(4/4,0); A(1,0) -> A(2,1) -> A(4,3) -> A(8,7) by y<=3; A(8,7) has y>3 and gives
    // B(8)A(8/7,0); B(x) counts down and becomes C below 1.
    SYLVA_LOAD_EXAMPLE(g, "param_1_10_2.lsys");
    Result<std::vector<LString>> all = deriveAllSteps(g, withSteps(6));
    ASSERT_TRUE(all.ok()) << diagnosticsText(all.diagnostics);
    ASSERT_EQ(all.value->size(), 7u);
    const std::vector<std::string> exact = {"B(2)A(4,4)", "B(1)B(4)A(1,0)", "B(0)B(3)A(2,1)",
                                            "CB(2)A(4,3)", "CB(1)A(8,7)"};
    for (size_t i = 0; i < exact.size(); ++i) {
        EXPECT_EQ(toText((*all.value)[i], g), exact[i]) << "step " << i;
    }
    // Step 5: C B(0) B(8) A(8/7, 0); the book rounds 8/7 to 1.143 (and 1.142857 to 6 places).
    const LString& s5 = (*all.value)[5];
    ASSERT_EQ(s5.size(), 4u);
    EXPECT_EQ(nameOf(g, s5, 0), "C");
    EXPECT_EQ(s5.paramCount(0), 0u);
    EXPECT_EQ(nameOf(g, s5, 1), "B");
    ASSERT_EQ(s5.paramCount(1), 1u);
    EXPECT_EQ(s5.paramsOf(1)[0], 0.0);
    EXPECT_EQ(nameOf(g, s5, 2), "B");
    ASSERT_EQ(s5.paramCount(2), 1u);
    EXPECT_EQ(s5.paramsOf(2)[0], 8.0);
    EXPECT_EQ(nameOf(g, s5, 3), "A");
    ASSERT_EQ(s5.paramCount(3), 2u);
    expectClose(s5.paramsOf(3)[0], 8.0 / 7.0, 1e-12, "A.x at step 5");
    EXPECT_NEAR(s5.paramsOf(3)[0], 1.142857, 1e-6);
    EXPECT_EQ(s5.paramsOf(3)[1], 0.0);
    // Step 6 (beyond the book): C C B(7) A(16/7, 8/7).
    const LString& s6 = (*all.value)[6];
    ASSERT_EQ(s6.size(), 4u);
    EXPECT_EQ(nameOf(g, s6, 0), "C");
    EXPECT_EQ(nameOf(g, s6, 1), "C");
    EXPECT_EQ(s6.paramCount(1), 0u);
    EXPECT_EQ(nameOf(g, s6, 2), "B");
    ASSERT_EQ(s6.paramCount(2), 1u);
    EXPECT_EQ(s6.paramsOf(2)[0], 7.0);
    EXPECT_EQ(nameOf(g, s6, 3), "A");
    ASSERT_EQ(s6.paramCount(3), 2u);
    expectClose(s6.paramsOf(3)[0], 16.0 / 7.0, 1e-12, "A.x at step 6");
    expectClose(s6.paramsOf(3)[1], 8.0 / 7.0, 1e-12, "A.y at step 6");
}

// ---------------------------------------------------------------------------------------------
// Figures 2.6-2.8: parametric trees. Tolerance 1e-12 (absolute below 1, relative above).
// ---------------------------------------------------------------------------------------------

constexpr double kTol = 1e-12;

struct MonopodialCase {
    const char* file;
    double r1, r2, a0, a2, d, wr;
};

const MonopodialCase kMonopodial[] = {
    {"fig2_6.lsys", 0.9, 0.6, 45, 45, 137.5, 0.707},
    {"fig2_6a.lsys", 0.9, 0.6, 45, 45, 137.5, 0.707},
    {"fig2_6b.lsys", 0.9, 0.9, 45, 45, 137.5, 0.707},
    {"fig2_6c.lsys", 0.9, 0.8, 45, 45, 137.5, 0.707},
    {"fig2_6d.lsys", 0.9, 0.7, 30, -30, 137.5, 0.707},
};

TEST(Abop, Fig2_6CountsMatchClosedForm) {
    // A -> !F[&B]/A, B -> !F[-$C]C, C -> !F[+$B]B (8 modules each); axiom A(1,10), n = 10.
    // Apices: one A always; laterals L(n) = #B + #C with L(n+1) = 2 L(n) + 1 => 2^n - 1.
    // Every apex makes one ! F [ ], so #! = #F = #[ = #] = sum_{k<n} 2^k = 2^n - 1.
    // & and / come from A only: n each. $ comes from B and C: sum_{k<n} (2^k - 1) = 2^n-1-n.
    // B and C alternate: b(n+1) = 1 + 2 c(n), c(n+1) = 2 b(n), so b(n) = (2^n - 1)/3 for even
    // n and (2^(n+1) - 1)/3 for odd n, c(n) = 2^n - 1 - b(n); #-(n) = sum_{k<n} b(k),
    // #+(n) = sum_{k<n} c(k). For n = 10: b = 341, c = 682, #- = 565, #+ = 448.
    // Length: 7 * 2^n - 6.
    for (const MonopodialCase& m : kMonopodial) {
        SCOPED_TRACE(m.file);
        SYLVA_LOAD_EXAMPLE(g, m.file);
        EXPECT_EQ(g.derivationLength, 10);
        SYLVA_DERIVE(s, g, DeriveOptions{});
        const int n = 10;
        const uint64_t p = ipow(2, n);
        auto b = [](int k) { return (k % 2 == 0 ? ipow(2, k) - 1 : ipow(2, k + 1) - 1) / 3; };
        uint64_t minus = 0, plus = 0;
        for (int k = 0; k < n; ++k) {
            minus += b(k);
            plus += ipow(2, k) - 1 - b(k);
        }
        EXPECT_EQ(b(n), 341u);
        EXPECT_EQ(minus, 565u);
        EXPECT_EQ(plus, 448u);
        expectCounts(s, g,
                     {{"A", 1},
                      {"B", b(n)},
                      {"C", p - 1 - b(n)},
                      {"!", p - 1},
                      {"F", p - 1},
                      {"[", p - 1},
                      {"]", p - 1},
                      {"&", 10},
                      {"/", 10},
                      {"$", p - 1 - n},
                      {"-", minus},
                      {"+", plus}});
        EXPECT_EQ(s.size(), 7 * p - 6);
    }
}

TEST(Abop, Fig2_6ParametersMatchHandComputation) {
    for (const MonopodialCase& m : kMonopodial) {
        SCOPED_TRACE(m.file);
        SYLVA_LOAD_EXAMPLE(g, m.file);
        SYLVA_DERIVE(s, g, DeriveOptions{});
        const int n = 10;
        ASSERT_GT(s.size(), 8u);
        // The string starts !(10)F(1)[&(a0)!(10 wr)F(r2)...: the trunk's first internode and
        // the first branch's first internode.
        EXPECT_EQ(toText(s, g).substr(0, 12), "!(10)F(1)[&(");
        expectClose(s.paramsOf(3)[0], m.a0, kTol, "first branching angle");
        EXPECT_EQ(nameOf(g, s, 4), "!");
        expectClose(s.paramsOf(4)[0], 10 * m.wr, kTol, "first branch width");
        EXPECT_EQ(nameOf(g, s, 5), "F");
        expectClose(s.paramsOf(5)[0], m.r2, kTol, "first branch length");
        // The trunk: the k-th F at depth 0 is F(r1^k), after !(10 wr^k), and each / is /(d).
        // The last module is the apex A(r1^n, 10 wr^n).
        const std::vector<int> depth = depths(s);
        int k = 0;
        for (size_t i = 0; i < s.size(); ++i) {
            if (depth[i] != 0) continue;
            const std::string& name = nameOf(g, s, i);
            if (name == "F") {
                expectClose(s.paramsOf(i)[0], std::pow(m.r1, k), kTol, "trunk F length");
                ASSERT_EQ(nameOf(g, s, i - 1), "!");
                expectClose(s.paramsOf(i - 1)[0], 10 * std::pow(m.wr, k), kTol, "trunk width");
                ++k;
            } else if (name == "/") {
                expectClose(s.paramsOf(i)[0], m.d, kTol, "divergence angle");
            }
        }
        EXPECT_EQ(k, n);
        const size_t last = s.size() - 1;
        ASSERT_EQ(nameOf(g, s, last), "A");
        expectClose(s.paramsOf(last)[0], std::pow(m.r1, n), kTol, "apex length");
        expectClose(s.paramsOf(last)[1], 10 * std::pow(m.wr, n), kTol, "apex width");
        // Every apex has width 10 wr^n (widths shrink by wr each step on every axis). The
        // lateral apices' lengths sum to S(n) with S(n+1) = (r1 + r2) S(n) + r2 r1^n, S(0) = 0:
        // S(n) = r2 sum_{k<n} r1^k (r1 + r2)^(n-1-k). Branch angles are a2 on - and +.
        double lateral = 0;
        for (size_t i = 0; i < s.size(); ++i) {
            const std::string& name = nameOf(g, s, i);
            if (name == "A" || name == "B" || name == "C") {
                expectClose(s.paramsOf(i)[1], 10 * std::pow(m.wr, n), kTol, "apex width");
                if (name != "A") lateral += s.paramsOf(i)[0];
            } else if (name == "+" || name == "-") {
                expectClose(s.paramsOf(i)[0], m.a2, kTol, "lateral branching angle");
            } else if (name == "&") {
                expectClose(s.paramsOf(i)[0], m.a0, kTol, "trunk branching angle");
            }
        }
        double want = 0;
        for (int j = 0; j < n; ++j)
            want += m.r2 * std::pow(m.r1, j) * std::pow(m.r1 + m.r2, n - 1 - j);
        expectClose(lateral, want, kTol, "sum of lateral apex lengths");
    }
}

struct SympodialCase {
    const char* file;
    double r1, r2, a1, a2, wr;
};

const SympodialCase kSympodial[] = {
    {"fig2_7.lsys", 0.9, 0.7, 10, 60, 0.707},  {"fig2_7a.lsys", 0.9, 0.7, 5, 65, 0.707},
    {"fig2_7b.lsys", 0.9, 0.7, 10, 60, 0.707}, {"fig2_7c.lsys", 0.9, 0.8, 20, 50, 0.707},
    {"fig2_7d.lsys", 0.9, 0.8, 35, 35, 0.707},
};

TEST(Abop, Fig2_7CountsMatchClosedForm) {
    // A -> !F[&B]/[&B] (11 modules, once), B -> !F[+$B][-$B] (12 modules); axiom A(1,10).
    // After n >= 1 steps: #A = 0, #B = 2^n; #! = #F = 1 + sum_{1<=k<n} 2^k = 2^n - 1;
    // #[ = #] = 2 (2^n - 1); #& = 2, #/ = 1; #+ = #- = sum_{1<=k<n} 2^k = 2^n - 2;
    // #$ = 2 (2^n - 2). Length: 11 * 2^n - 11.
    for (const SympodialCase& m : kSympodial) {
        SCOPED_TRACE(m.file);
        SYLVA_LOAD_EXAMPLE(g, m.file);
        EXPECT_EQ(g.derivationLength, 10);
        SYLVA_DERIVE(s, g, DeriveOptions{});
        const uint64_t p = ipow(2, 10);
        expectCounts(s, g,
                     {{"B", p},
                      {"!", p - 1},
                      {"F", p - 1},
                      {"[", 2 * (p - 1)},
                      {"]", 2 * (p - 1)},
                      {"&", 2},
                      {"/", 1},
                      {"+", p - 2},
                      {"-", p - 2},
                      {"$", 2 * (p - 2)}});
        EXPECT_EQ(s.size(), 11 * p - 11);
    }
}

TEST(Abop, Fig2_7ParametersMatchHandComputation) {
    for (const SympodialCase& m : kSympodial) {
        SCOPED_TRACE(m.file);
        SYLVA_LOAD_EXAMPLE(g, m.file);
        SYLVA_DERIVE(s, g, DeriveOptions{});
        const int n = 10;
        EXPECT_EQ(toText(s, g).substr(0, 12), "!(10)F(1)[&(");
        expectClose(s.paramsOf(3)[0], m.a1, kTol, "first branching angle");
        // The first apex in the string always took the first (r1) branch, the last one always
        // the second (r2) branch. Every apex has width 10 wr^n. An apex that took the r2
        // branch j times has length r1^(n-j) r2^j and there are C(n, j) of them, so the
        // lengths sum to (r1 + r2)^n. F's: the internodes made at step k (0-based) sum to
        // (r1 + r2)^k, so all F's sum to sum_{k<n} (r1 + r2)^k.
        std::vector<size_t> apices;
        double apexSum = 0, fSum = 0;
        for (size_t i = 0; i < s.size(); ++i) {
            const std::string& name = nameOf(g, s, i);
            if (name == "B") {
                apices.push_back(i);
                apexSum += s.paramsOf(i)[0];
                expectClose(s.paramsOf(i)[1], 10 * std::pow(m.wr, n), kTol, "apex width");
            } else if (name == "F") {
                fSum += s.paramsOf(i)[0];
            } else if (name == "+") {
                expectClose(s.paramsOf(i)[0], m.a1, kTol, "angle a1");
            } else if (name == "-") {
                expectClose(s.paramsOf(i)[0], m.a2, kTol, "angle a2");
            }
        }
        ASSERT_EQ(apices.size(), 1024u);
        expectClose(s.paramsOf(apices.front())[0], std::pow(m.r1, n), kTol, "first apex");
        expectClose(s.paramsOf(apices.back())[0], std::pow(m.r2, n), kTol, "last apex");
        expectClose(apexSum, std::pow(m.r1 + m.r2, n), kTol, "sum of apex lengths");
        double want = 0;
        for (int k = 0; k < n; ++k) want += std::pow(m.r1 + m.r2, k);
        expectClose(fSum, want, kTol, "sum of internode lengths");
    }
}

struct TernaryCase {
    const char* file;
    int n;
    double d1, d2, a, lr;
    std::array<double, 3> tropism;
    double elasticity;
};

const TernaryCase kTernary[] = {
    {"fig2_8.lsys", 6, 94.74, 132.63, 18.95, 1.109, {0, -1, 0}, 0.22},
    {"fig2_8a.lsys", 6, 94.74, 132.63, 18.95, 1.109, {0, -1, 0}, 0.22},
    {"fig2_8b.lsys", 8, 137.5, 137.5, 18.95, 1.109, {0, -1, 0}, 0.14},
    {"fig2_8c.lsys", 8, 112.5, 157.5, 22.5, 1.790, {-0.02, -1, 0}, 0.27},
    {"fig2_8d.lsys", 6, 180, 252, 36, 1.070, {-0.61, 0.77, -0.19}, 0.40},
};
constexpr double kVr = 1.732;

TEST(Abop, Fig2_8TropismStatementsAreParsed) {
    for (const TernaryCase& t : kTernary) {
        SCOPED_TRACE(t.file);
        SYLVA_LOAD_EXAMPLE(g, t.file);
        EXPECT_EQ(g.derivationLength, t.n);
        ASSERT_TRUE(g.turtle.tropismDirection.has_value());
        EXPECT_EQ(*g.turtle.tropismDirection, t.tropism);
        ASSERT_TRUE(g.turtle.elasticity.has_value());
        EXPECT_EQ(*g.turtle.elasticity, t.elasticity);
    }
}

TEST(Abop, Fig2_8CountsMatchClosedForm) {
    // Axiom !(1)F(200)/(45)A; A -> !F[&FA]/[&FA]/[&FA] (19 modules: 1 !, 4 F, 3 [, 3 ], 3 &,
    // 2 /, 3 A); F and ! are rewritten one to one. #A(n) = 3^n; the A's rewritten so far
    // number sum_{k<n} 3^k = (3^n - 1)/2 = R, so #! = 1 + R, #F = 1 + 4R, #[ = #] = #& = 3R,
    // #/ = 1 + 2R = 3^n. Length: 4 + 18R (the axiom's 4 modules and 18 more per rewritten A).
    for (const TernaryCase& t : kTernary) {
        SCOPED_TRACE(t.file);
        SYLVA_LOAD_EXAMPLE(g, t.file);
        SYLVA_DERIVE(s, g, DeriveOptions{});
        const uint64_t x = ipow(3, t.n);
        const uint64_t r = (x - 1) / 2;
        expectCounts(s, g,
                     {{"A", x},
                      {"!", 1 + r},
                      {"F", 1 + 4 * r},
                      {"[", 3 * r},
                      {"]", 3 * r},
                      {"&", 3 * r},
                      {"/", x}});
        EXPECT_EQ(s.size(), 4 + 18 * r);
    }
}

TEST(Abop, Fig2_8ParametersMatchHandComputation) {
    for (const TernaryCase& t : kTernary) {
        SCOPED_TRACE(t.file);
        SYLVA_LOAD_EXAMPLE(g, t.file);
        SYLVA_DERIVE(s, g, DeriveOptions{});
        const int n = t.n;
        // The string starts !(vr^n)F(200 lr^n)/(45)!(vr^n)F(50 lr^(n-1))[&(a)F(50 lr^(n-1)):
        // the axiom's ! and F were scaled n times; the ! made at step 1 is !(vr) scaled n-1
        // times; the F's made at step 1 were scaled n-1 times.
        ASSERT_GT(s.size(), 8u);
        EXPECT_EQ(nameOf(g, s, 0), "!");
        expectClose(s.paramsOf(0)[0], std::pow(kVr, n), kTol, "first width");
        EXPECT_EQ(nameOf(g, s, 1), "F");
        expectClose(s.paramsOf(1)[0], 200 * std::pow(t.lr, n), kTol, "first F");
        EXPECT_EQ(nameOf(g, s, 2), "/");
        EXPECT_EQ(s.paramsOf(2)[0], 45.0);
        EXPECT_EQ(nameOf(g, s, 3), "!");
        expectClose(s.paramsOf(3)[0], std::pow(kVr, n), kTol, "second width");
        EXPECT_EQ(nameOf(g, s, 4), "F");
        expectClose(s.paramsOf(4)[0], 50 * std::pow(t.lr, n - 1), kTol, "second F");
        EXPECT_EQ(nameOf(g, s, 5), "[");
        EXPECT_EQ(nameOf(g, s, 6), "&");
        expectClose(s.paramsOf(6)[0], t.a, kTol, "branching angle");
        // The string ends F(50)A followed by n ]'s: the last F was made in the last step.
        const size_t end = s.size();
        for (int k = 1; k <= n; ++k) EXPECT_EQ(s.sym[end - k], kSymPop);
        ASSERT_EQ(nameOf(g, s, end - n - 1), "A");
        ASSERT_EQ(nameOf(g, s, end - n - 2), "F");
        EXPECT_EQ(s.paramsOf(end - n - 2)[0], 50.0);
        // Sums: F lengths 200 lr^n + sum_{k=1..n} 4 * 3^(k-1) * 50 lr^(n-k); widths
        // vr^n + sum_{k=1..n} 3^(k-1) vr^(n-k+1); / angles alternate d1, d2 inside A's
        // successors (the axiom's is 45).
        double fSum = 0, wSum = 0;
        uint64_t d1Count = 0, d2Count = 0;
        for (size_t i = 0; i < s.size(); ++i) {
            const std::string& name = nameOf(g, s, i);
            if (name == "F") fSum += s.paramsOf(i)[0];
            if (name == "!") wSum += s.paramsOf(i)[0];
            if (name == "/" && i != 2) {
                const double v = s.paramsOf(i)[0];
                if (std::abs(v - t.d1) <= kTol * v) ++d1Count;
                if (std::abs(v - t.d2) <= kTol * v) ++d2Count;
            }
        }
        double fWant = 200 * std::pow(t.lr, n), wWant = std::pow(kVr, n);
        for (int k = 1; k <= n; ++k) {
            fWant += 4 * std::pow(3.0, k - 1) * 50 * std::pow(t.lr, n - k);
            wWant += std::pow(3.0, k - 1) * std::pow(kVr, n - k + 1);
        }
        expectClose(fSum, fWant, kTol, "sum of F lengths");
        expectClose(wSum, wWant, kTol, "sum of widths");
        const uint64_t r = (ipow(3, n) - 1) / 2;
        if (t.d1 == t.d2) {
            EXPECT_EQ(d1Count, 2 * r);
        } else {
            EXPECT_EQ(d1Count, r);
            EXPECT_EQ(d2Count, r);
        }
    }
}

}  // namespace
}  // namespace sylva::lsys
