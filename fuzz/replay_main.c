/* A main for the fuzz targets without libFuzzer: feeds each file named on
 * the command line to LLVMFuzzerTestOneInput once. Built with the ordinary
 * toolchain (and SANITIZE= when given), so that the saved crash inputs of
 * tests/fuzz-regressions/ replay in `make test` without clang. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

int main(int argc, char **argv)
{
    if (LLVMFuzzerInitialize)
        LLVMFuzzerInitialize(&argc, &argv);
    static uint8_t buf[1 << 20];
    for (int i = 1; i < argc; i++) {
        FILE *f = fopen(argv[i], "rb");
        if (!f) {
            perror(argv[i]);
            return 2;
        }
        const size_t n = fread(buf, 1, sizeof buf, f);
        fclose(f);
        LLVMFuzzerTestOneInput(buf, n);
        printf("replayed %s (%zu bytes): ok\n", argv[i], n);
    }
    return 0;
}
