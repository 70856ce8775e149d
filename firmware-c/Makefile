# The C example firmware for QEMU's mps2-an386 (Cortex-M4F): `make run` builds it with
# Debian's gcc-arm-none-eabi and runs it; `make run-arm` the two-section arm's firmware
# (arm.c); `make size` prints the controller's code size.
CC = arm-none-eabi-gcc
SIZE = arm-none-eabi-size
CPU = -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
# The module's promise: C99, every warning an error, -Wconversion -Wdouble-promotion for
# f32, and no contraction of a * b + c into a fused multiply-add (reproducible results).
CFLAGS = -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wdouble-promotion \
	-ffp-contract=off -ffreestanding -Os -ffunction-sections -fdata-sections -g
GENERATED = ../generated/c
OUT = build
QEMU = qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -monitor none \
	-serial none -semihosting-config enable=on,target=native -kernel

$(OUT)/firmware.elf: main.c print.h startup.c semihosting.h link.ld $(GENERATED)/paper_line.c $(GENERATED)/paper_line.h
	mkdir -p $(OUT)
	$(CC) $(CPU) $(CFLAGS) -I$(GENERATED) -nostdlib -Wl,--gc-sections -T link.ld \
		main.c startup.c $(GENERATED)/paper_line.c -lgcc -o $@

# An arm of two sections (six tendons): the same board, generated/c/two_section_line.c.
$(OUT)/arm.elf: arm.c print.h startup.c semihosting.h link.ld $(GENERATED)/two_section_line.c $(GENERATED)/two_section_line.h
	mkdir -p $(OUT)
	$(CC) $(CPU) $(CFLAGS) -I$(GENERATED) -nostdlib -Wl,--gc-sections -T link.ld \
		arm.c startup.c $(GENERATED)/two_section_line.c -lgcc -o $@

run: $(OUT)/firmware.elf
	$(QEMU) $<

run-arm: $(OUT)/arm.elf
	$(QEMU) $<

size: $(OUT)/firmware.elf
	$(SIZE) $<

clean:
	rm -rf $(OUT)

.PHONY: run run-arm size clean
