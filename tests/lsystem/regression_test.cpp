// Bugs that were found and fixed, each with a test named after what broke.

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"

namespace sylva::lsys {
namespace {

Grammar grammarOf(const std::string& text) {
    Result<Grammar> r = parseGrammarString(text, "test.lsys");
    EXPECT_TRUE(r.ok()) << (r.diagnostics.empty() ? "" : formatDiagnostic(r.diagnostics[0]));
    return r.ok() ? std::move(*r.value) : Grammar{};
}

TEST(Regression, ChosenStochasticProductionRunsItsStatementsOnce) {
    // The pre-block of a chosen stochastic production ran twice (once to test it, once to
    // rebind it), so a global counter advanced by 2 per module.
    Grammar g = grammarOf(
        "Start: { count = 0; }\n"
        "axiom: A A A\n"
        "A : { count = count + 1; } * --> B(count) : 1\n");
    DeriveOptions o;
    o.steps = 1;
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(toText(*s.value, g), "B(1)B(2)B(3)");
}

// SplitMix64's finaliser (Steele, Lea, Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014), written out here from the paper's constants, not taken from vm.h.
uint64_t splitMix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// The k-th number (k = 1, 2, ...) that production `production`'s statements draw with ran(1)
// for module `index` in step `step`, as docs/grammar.md ("Randomness and determinism") and
// lsystem/vm.h document the stream: key = mix(mix(mix(seed ^ phase << 56) ^ step) ^ index)
// ^ mix(production + 1) (phase 0 for productions), the k-th draw is the top 53 bits of
// mix(key ^ mix(k)) over 2^53.
double documentedRan(uint64_t seed, uint64_t step, uint64_t index, uint64_t production, int k) {
    uint64_t key =
        splitMix64(splitMix64(splitMix64(seed) ^ step) ^ index) ^ splitMix64(production + 1);
    uint64_t bits = splitMix64(key ^ splitMix64(static_cast<uint64_t>(k)));
    return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

TEST(Regression, ChosenStochasticProductionKeepsItsLocals) {
    // The successor must see the locals computed when the production was tested, including
    // random ones: x and y are the first and second draws of the chosen production's stream
    // for module 0 in step 1 (a second evaluation, or lost locals, would give other numbers
    // or zeros). Whichever production is chosen, its successor's parameters are known exactly.
    Grammar g = grammarOf(
        "seed: 3\n"
        "axiom: A\n"
        "A : { x = ran(1); y = ran(1); } * --> B(x, y) : 50\n"
        "A : { x = ran(1); y = ran(1); } * --> C(x, y) : 50\n");
    DeriveOptions o;
    o.steps = 1;
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    ASSERT_EQ(s.value->size(), 1u);
    ASSERT_EQ(s.value->params.size(), 2u);
    const std::string& sym = g.symbols[s.value->sym[0]];
    ASSERT_TRUE(sym == "B" || sym == "C") << sym;
    uint64_t production = sym == "B" ? 0 : 1;
    double x = documentedRan(3, 1, 0, production, 1);
    double y = documentedRan(3, 1, 0, production, 2);
    EXPECT_EQ(s.value->params[0], x);
    EXPECT_EQ(s.value->params[1], y);
    EXPECT_NE(x, y);
}

TEST(Regression, HomomorphismReadsTheDerivationsGlobals) {
    // The homomorphism evaluated with all globals at 0.
    Grammar g = grammarOf(
        "Start: { k = 5; }\n"
        "axiom: X\n"
        "X --> Y(k)\n"
        "homomorphism\n"
        "Y(a) --> Z(a, k)\n");
    DeriveOptions o;
    o.steps = 1;
    Result<Derivation> d = Derivation::begin(g, o);
    ASSERT_TRUE(d.ok());
    ASSERT_TRUE(d.value->step().empty());
    Result<LString> h = d.value->interpreted();
    ASSERT_TRUE(h.ok());
    EXPECT_EQ(toText(*h.value, g), "Z(5,5)");
}

TEST(Regression, UppercaseKeywordGetsASuggestion) {
    Result<Grammar> r = parseGrammarString("AXIOM: F\n", "test.lsys");
    ASSERT_FALSE(r.diagnostics.empty());
    EXPECT_NE(r.diagnostics[0].message.find("did you mean 'axiom'?"), std::string::npos)
        << r.diagnostics[0].message;
}

TEST(Regression, EmptySuccessorInAParallelStep) {
    // An empty successor passed a null pointer to memcpy (found by the fuzzer); run it on a
    // string long enough to be split between threads.
    Grammar g = grammarOf("axiom: A\nA --> AAB\nB --> *\n");
    DeriveOptions o;
    o.steps = 18;  // 2^18 A's, and the B's of the last step
    o.threads = 2;
    Result<LString> s = derive(g, o);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s.value->size(), (1u << 18) + (1u << 17));
}

}  // namespace
}  // namespace sylva::lsys
