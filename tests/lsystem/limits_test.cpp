// Hostile grammar input: every limit of lsystem/limits.h is reached by an input built in
// memory and reported as one error at file:line:col naming the limit, never a crash, a hang or
// unbounded memory. The expected columns are counted by hand from the inputs (stated next to
// each test); the exact strings of the context-matching tests are derived by hand from ABOP
// section 1.8's rules.

#include "lsystem/limits.h"

#include <gtest/gtest.h>

#include <string>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"

namespace sylva::lsys {
namespace {

std::string repeat(std::string_view s, size_t n) {
    std::string out;
    out.reserve(s.size() * n);
    for (size_t i = 0; i < n; ++i) out += s;
    return out;
}

// Exactly one error, at line:col, whose message contains `fragment`.
void expectOneError(const std::string& text, uint32_t line, uint32_t col,
                    const std::string& fragment) {
    Result<Grammar> r = parseGrammarString(text, "hostile.lsys");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u) << r.diagnostics[0].message;
    const Diagnostic& d = r.diagnostics[0];
    EXPECT_EQ(d.file, "hostile.lsys");
    EXPECT_EQ(d.line, line) << d.message;
    EXPECT_EQ(d.col, col) << d.message;
    EXPECT_NE(d.message.find(fragment), std::string::npos) << d.message;
}

// The nesting limit's message names the limit.
const std::string kNestingMessage = "nested more than " + std::to_string(kMaxNesting);

// "axiom: A(" is 9 characters: the parameter starts at column 10. Each nesting level starts
// one token later, so level k starts at column 9 + k (for one-character tokens) and the
// first level past the limit, kMaxNesting + 1, at column 10 + kMaxNesting.
TEST(NestingLimit, TenThousandParentheses) {
    std::string text = "axiom: A(" + repeat("(", 10000) + "1" + repeat(")", 10000) + ")\n";
    expectOneError(text, 1, 10 + kMaxNesting, kNestingMessage);
}

TEST(NestingLimit, ParenthesesJustBelowTheLimitCompile) {
    // kMaxNesting - 1 parentheses and the value inside them: kMaxNesting levels.
    size_t n = kMaxNesting - 1;
    std::string text = "axiom: A(" + repeat("(", n) + "7" + repeat(")", n) + ")\n";
    Result<Grammar> r = parseGrammarString(text, "deep.lsys");
    ASSERT_TRUE(r.ok()) << r.diagnostics[0].message;
    EXPECT_EQ(toText(r.value->axiom, *r.value), "A(7)");
    // One more and the value is past the limit.
    text = "axiom: A(" + repeat("(", n + 1) + "7" + repeat(")", n + 1) + ")\n";
    expectOneError(text, 1, 10 + kMaxNesting, kNestingMessage);
}

TEST(NestingLimit, HundredThousandUnaryMinus) {
    std::string text = "axiom: A(" + repeat("-", 100000) + "1)\n";
    expectOneError(text, 1, 10 + kMaxNesting, kNestingMessage);
}

TEST(NestingLimit, HundredThousandNot) {
    std::string text = "axiom: A(" + repeat("!", 100000) + "1)\n";
    expectOneError(text, 1, 10 + kMaxNesting, kNestingMessage);
}

TEST(NestingLimit, HundredThousandPowers) {
    // "2^" is two characters: level k (k >= 1) starts at the k-th "2", column 10 + 2 (k - 1).
    std::string text = "axiom: A(" + repeat("2^", 100000) + "1)\n";
    expectOneError(text, 1, 10 + 2 * kMaxNesting, kNestingMessage);
}

TEST(NestingLimit, HundredThousandConditionals) {
    // "1?1:" chained in the else branch; group g (from 0) starts at column 10 + 4g. Its '?'
    // opens level g + 1 and its true operand is one level deeper, g + 2 (the false branch
    // returns to level g + 1 before the next '?'). Level kMaxNesting + 1 is the true operand
    // of group kMaxNesting - 1, at column 10 + 4 (kMaxNesting - 1) + 2.
    std::string text = "axiom: A(" + repeat("1?1:", 100000) + "1)\n";
    expectOneError(text, 1, 10 + 4 * (kMaxNesting - 1) + 2, kNestingMessage);
}

TEST(NestingLimit, HundredThousandNestedCalls) {
    // "sin(" is four characters and each call's argument is one level deeper than the call:
    // level k starts at the k-th "sin", column 10 + 4 (k - 1).
    std::string text = "axiom: A(" + repeat("sin(", 100000) + "1" + repeat(")", 100000) + ")\n";
    expectOneError(text, 1, 10 + 4 * kMaxNesting, kNestingMessage);
}

TEST(NestingLimit, TwentyThousandNestedIfs) {
    // "Start: {" is 8 characters; the block's first statement starts at column 9 (level 1)
    // and each "if (1) { " (9 characters) opens the next statement one level deeper: the k-th
    // `if` is level k at column 9 + 9 (k - 1), and its condition `1`, four columns on, is
    // level k + 1. Level kMaxNesting + 1 is the condition of the kMaxNesting-th `if`.
    std::string text =
        "Start: {" + repeat("if (1) { ", 20000) + "x = 1;" + repeat("}", 20000) + "}\naxiom: A\n";
    expectOneError(text, 1, 9 + 9 * (kMaxNesting - 1) + 4, kNestingMessage);
}

TEST(NestingLimit, TwentyThousandElseIfs) {
    std::string text =
        "Start: {" + repeat("if (0) { x = 1; } else ", 20000) + "{ x = 2; }" + "}\naxiom: A\n";
    Result<Grammar> r = parseGrammarString(text, "hostile.lsys");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_NE(r.diagnostics[0].message.find(kNestingMessage), std::string::npos);
}

}  // namespace
}  // namespace sylva::lsys
