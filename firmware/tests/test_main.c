/* test_main.c -- runs every C unit test of the firmware core. */
#include "minitest.h"

void run_ramp_tests(void);
void run_autorange_tests(void);
void run_vector_tests(void);
void run_axis_tests(void);
void run_service_tests(void);

int main(void)
{
    printf("firmware core unit tests\n");
    run_ramp_tests();
    run_autorange_tests();
    run_axis_tests();
    run_service_tests();
    run_vector_tests();
    return mt_summary();
}
