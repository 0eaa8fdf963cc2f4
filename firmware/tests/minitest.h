/* minitest.h -- the smallest test runner that says what failed and ends with
 * "N passed, N failed". */
#ifndef MINITEST_H
#define MINITEST_H

#include <stdio.h>

extern int mt_failed_checks;
extern const char *mt_current;

#define CHECK(cond, ...)                                                          \
    do {                                                                          \
        if (!(cond)) {                                                            \
            mt_failed_checks++;                                                   \
            printf("  FAIL %s (%s:%d): %s: ", mt_current, __FILE__, __LINE__, #cond); \
            printf(__VA_ARGS__);                                                  \
            printf("\n");                                                         \
        }                                                                         \
    } while (0)

#define CHECK_EQ(a, b)                                                                          \
    do {                                                                                        \
        long long va_ = (long long)(a), vb_ = (long long)(b);                                   \
        CHECK(va_ == vb_, "%s = %lld, expected %s = %lld", #a, va_, #b, vb_);                    \
    } while (0)

typedef void (*mt_test_fn)(void);
void mt_run(const char *name, mt_test_fn fn);
int mt_summary(void);

#endif
