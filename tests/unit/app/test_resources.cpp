// app: what the machine offers a run (resources.hpp).
#include "isph/app/resources.hpp"

#include <gtest/gtest.h>

using isph::app::bracketed_choice;

TEST(Resources, BracketedChoiceIsTheKernelsSelectedMode)
{
    // The three forms /sys/kernel/mm/transparent_hugepage/enabled takes.
    EXPECT_EQ(bracketed_choice("always [madvise] never"), "madvise");
    EXPECT_EQ(bracketed_choice("[always] madvise never"), "always");
    EXPECT_EQ(bracketed_choice("always madvise [never]\n"), "never");
    // No selection, or an empty one: nothing.
    EXPECT_EQ(bracketed_choice("always madvise never"), "");
    EXPECT_EQ(bracketed_choice("[]"), "");
    EXPECT_EQ(bracketed_choice(""), "");
    EXPECT_EQ(bracketed_choice("a ] b [ c"), "");
}

TEST(Resources, TransparentHugePageModeIsAKernelModeOrUnknown)
{
    const std::string mode = isph::app::transparent_huge_pages_mode();
    EXPECT_TRUE(mode == "always" || mode == "madvise" || mode == "never" || mode == "unknown")
        << mode;
}
