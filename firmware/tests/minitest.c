/* minitest.c -- runner state and the closing summary line. */
#include "minitest.h"

int mt_failed_checks;
const char *mt_current;
static int passed, failed;

void mt_run(const char *name, mt_test_fn fn)
{
    int before = mt_failed_checks;
    mt_current = name;
    fn();
    if (mt_failed_checks == before) {
        passed++;
        printf("  ok   %s\n", name);
    } else {
        failed++;
    }
}

int mt_summary(void)
{
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
