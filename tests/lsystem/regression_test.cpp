// Bugs that were found and fixed, each with a test named after what broke.

#include <gtest/gtest.h>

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

TEST(Regression, ChosenStochasticProductionKeepsItsLocals) {
    // The successor must see the locals computed when the production was tested, including
    // random ones: two calls of ran() in one module give two different numbers, both in [0,1).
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
    double x = s.value->params[0], y = s.value->params[1];
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
    EXPECT_GE(y, 0.0);
    EXPECT_LT(y, 1.0);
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
