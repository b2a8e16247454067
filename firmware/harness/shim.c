// A small C face of libsimavr for the Rust harness (src/lib.rs): load an ELF, run, peek and
// poke SRAM, UART bytes in and out, ADC and pin injection, EEPROM, the cycle counter.
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>
#include <simavr/avr_uart.h>
#include <simavr/avr_adc.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_eeprom.h>
#include <simavr/avr_extint.h>

#define TB_BUF 4096

typedef struct tb_sim {
	avr_t *avr;
	uint8_t out[TB_BUF];      // bytes the firmware sent on UART0, not yet taken
	uint32_t out_len;
	uint8_t in[TB_BUF];       // bytes waiting to go into UART0
	uint32_t in_head, in_len;
	int xoff;
	uint64_t byte_cycles; // bytes go in at the line's rate, as from a real wire
	int feeding;
	uint16_t min_sp; uint32_t min_sp_pc; // the deepest stack seen, and where
	int sp_half; // SPH written, SPL not yet: the stack pointer is half old, half new
	uint32_t time_pc; int timing; uint16_t time_sp; uint64_t time_t0; // a function timed
	uint64_t time_n, time_sum, time_max; // its calls: how many, cycles in all, the most
	// The control step as a whole: from the tick interrupt's first instruction to the next
	// `sleep` the core executes (tb_time_tick).
	uint32_t tick_pc; int ticking; uint64_t tick_t0, tick_n, tick_sum, tick_max;
	uint16_t tick_step; uint8_t tick_step0; // a byte the step changes, and its value at the start
	uint64_t *profile; // cycles spent at each flash word while profiling is on (NULL: off)
	uint32_t profile_words;
	int profiling;
	uint8_t ext_mask[8], ext_value[8]; // pins driven from outside, ports 'A'..'H'
	// A 74HC595 shift register on three pins of one port (processor in the loop).
	uint8_t sr_data, sr_latch, sr_clock, sr_port_last, sr_shift, sr_out;
	int sr_on;
	int lean; // tb_run keeps no books (stack depth) unless timing or profiling is on
	int edge_only; // INT0/INT1 low levels are not polled every cycle (tb_level_poll)
} tb_sim;

static void no_sleep(avr_t *avr, avr_cycle_count_t how_long) { (void)avr; (void)how_long; }

// simavr's messages go to stderr, errors only: stdout stays the caller's (the report's JSON).
static void to_stderr(avr_t *avr, const int level, const char *format, va_list ap) {
	(void)avr;
	if (level <= LOG_ERROR) vfprintf(stderr, format, ap);
}

static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq;
	tb_sim *s = param;
	if (s->out_len < TB_BUF) s->out[s->out_len++] = (uint8_t)value;
}
static void uart_xon(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)value;
	((tb_sim *)param)->xoff = 0;
}
static void uart_xoff(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq; (void)value;
	((tb_sim *)param)->xoff = 1;
}

// Load `elf` on a new `mcu` at `freq` Hz; NULL if the core or the file is not found.
// A new simavr core `mcu` with `elf` loaded, or NULL and why in `*why` (1: the ELF cannot be
// read, 2: no such core, 3: the image is larger than the core's flash, `sizes` = image and
// flash bytes), instead of simavr's abort() on an image that does not fit.
tb_sim *tb_new(const char *mcu, const char *elf, uint32_t freq, int *why, uint32_t *sizes) {
	avr_global_logger_set(to_stderr);
	elf_firmware_t fw;
	memset(&fw, 0, sizeof fw);
	*why = 0;
	if (elf_read_firmware(elf, &fw) != 0) { *why = 1; return NULL; }
	avr_t *avr = avr_make_mcu_by_name(mcu);
	if (!avr) { free(fw.flash); *why = 2; return NULL; }
	avr_init(avr);
	if (fw.flashsize > avr->flashend + 1) {
		sizes[0] = fw.flashsize; sizes[1] = avr->flashend + 1;
		free(fw.flash);
		avr_terminate(avr);
		*why = 3;
		return NULL;
	}
	avr->log = LOG_NONE;
	fw.frequency = freq;
	strncpy(fw.mmcu, mcu, sizeof fw.mmcu - 1);
	avr_load_firmware(avr, &fw);
	avr->frequency = freq;
	avr->vcc = avr->avcc = avr->aref = 5000;
	avr->sleep = no_sleep;
	tb_sim *s = calloc(1, sizeof *s);
	s->avr = avr;
	s->byte_cycles = (uint64_t)freq * 10 / 9600;
	avr_irq_t *u = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), 0);
	if (u) {
		avr_irq_register_notify(u + UART_IRQ_OUTPUT, uart_out, s);
		avr_irq_register_notify(u + UART_IRQ_OUT_XON, uart_xon, s);
		avr_irq_register_notify(u + UART_IRQ_OUT_XOFF, uart_xoff, s);
		uint32_t flags = 0;
		avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
		flags &= ~(AVR_UART_FLAG_POLL_SLEEP | AVR_UART_FLAG_STDIO);
		avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
	}
	return s;
}

// Time every call of the function at byte address `pc` (0: none), from its first
// instruction until it returns (its return address popped); interrupts in between count.
void tb_time(tb_sim *s, uint32_t pc) {
	s->time_pc = pc; s->timing = 0; s->time_n = s->time_sum = s->time_max = 0;
}
// Time each control step from the first instruction of the interrupt vector at byte address
// `pc` (the tick's; 0: none) to the next `sleep` instruction: the interrupt, the main loop's
// work after it and any interrupt taken meanwhile, up to the core going to sleep. Only the
// intervals in which the byte at `step` (the step counter's low byte) changed count: a timer
// interrupt that runs no control step (the ATmega328P's every other 16 ms) is not a step.
void tb_time_tick(tb_sim *s, uint32_t pc, uint16_t step) {
	s->tick_pc = pc; s->tick_step = step; s->ticking = 0;
	s->tick_n = s->tick_sum = s->tick_max = 0;
}
void tb_ticked(tb_sim *s, uint64_t *n, uint64_t *sum, uint64_t *max) {
	*n = s->tick_n; *sum = s->tick_sum; *max = s->tick_max;
}
// The calls timed so far: how many, their cycles in all, the most.
void tb_timed(tb_sim *s, uint64_t *n, uint64_t *sum, uint64_t *max) {
	*n = s->time_n; *sum = s->time_sum; *max = s->time_max;
}

// Profiling: while on, the cycles of each instruction are added to its flash word's count.
void tb_profile(tb_sim *s, int on) {
	if (!s->profile) {
		s->profile_words = (s->avr->flashend + 1) / 2;
		s->profile = calloc(s->profile_words, sizeof *s->profile);
	}
	s->profiling = on && s->profile;
}
// Forget the counts so far.
void tb_profile_clear(tb_sim *s) {
	if (s->profile) memset(s->profile, 0, s->profile_words * sizeof *s->profile);
}
// Copy the counts of the first `words` flash words; returns how many were copied.
uint32_t tb_profile_take(tb_sim *s, uint64_t *buf, uint32_t words) {
	uint32_t n = s->profile ? (words < s->profile_words ? words : s->profile_words) : 0;
	if (n) memcpy(buf, s->profile, n * sizeof *buf);
	return n;
}

static void apply_level_poll(tb_sim *s) {
	for (uint8_t i = 0; i < 2; i++)
		if (avr_extint_is_strict_lvl_trig(s->avr, i) >= 0) avr_extint_set_strict_lvl_trig(s->avr, i, !s->edge_only);
}

// Whether a low level on INT0/INT1's pins is polled every cycle (on, simavr's default) so that
// a level-triggered external interrupt fires again and again while it is held; off, simavr
// looks at the pin's falling edge only. While polling, each cycle is a timer event, so a
// button held on one of those pins makes the simulation slow. The choice holds over resets.
void tb_level_poll(tb_sim *s, int on) {
	s->edge_only = !on;
	apply_level_poll(s);
}

void tb_free(tb_sim *s) {
	if (!s) return;
	free(s->profile);
	avr_terminate(s->avr);
	free(s);
}

// Feeds UART0 one byte per byte time from a cycle timer, so the bytes also arrive (and wake
// the core) while it sleeps: simavr skips a sleeping core straight to its next timer.
static avr_cycle_count_t feed_uart(avr_t *avr, avr_cycle_count_t when, void *param) {
	tb_sim *s = param;
	avr_irq_t *u = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), 0);
	if (!u || s->in_len == 0) { s->feeding = 0; return 0; }
	if (!s->xoff) {
		avr_raise_irq(u + UART_IRQ_INPUT, s->in[s->in_head]);
		s->in_head = (s->in_head + 1) % TB_BUF;
		s->in_len--;
	}
	return when + s->byte_cycles;
}

// Run until the cycle counter has advanced by `cycles`, or `data[addr] == value` when
// `addr` is not 0. Returns 0 on reaching the condition or the cycles, 1 if the core stopped
// or crashed.
int tb_run(tb_sim *s, uint64_t cycles, uint16_t addr, uint8_t value) {
	avr_t *avr = s->avr;
	avr_cycle_count_t end = avr->cycle + cycles;
	if (s->lean && !s->time_pc && !s->tick_pc && !s->profiling) {
		// The same instructions and cycles, without the stack watch.
		while (avr->cycle < end) {
			if (addr && avr->data[addr] == value) return 0;
			int st = avr_run(avr);
			if (st == cpu_Done || st == cpu_Crashed) return 1;
		}
		return (addr && avr->data[addr] != value) ? 2 : 0;
	}
	while (avr->cycle < end) {
		if (addr && avr->data[addr] == value) return 0;
		// A frame is made or freed by writing SPH, then SPL (interrupts off in between):
		// between the two the stack pointer is neither the old nor the new one and nothing
		// is pushed, so it is not a depth. `out A, Rr` is 1011 1AAr rrrr AAAA.
		uint32_t pc = avr->pc;
		if (s->time_pc && !s->timing && pc == s->time_pc) {
			s->timing = 1;
			s->time_t0 = avr->cycle;
			s->time_sp = avr->data[R_SPL] | (avr->data[R_SPH] << 8);
		}
		uint16_t op = pc + 1 < avr->flashend ? avr->flash[pc] | (avr->flash[pc + 1] << 8) : 0;
		avr_cycle_count_t c0 = avr->cycle;
		if (s->tick_pc && !s->ticking && pc == s->tick_pc) {
			s->ticking = 1; s->tick_t0 = c0; s->tick_step0 = avr->data[s->tick_step];
		}
		if (s->ticking && op == 0x9588) { // sleep: the step is done
			uint64_t dt = c0 - s->tick_t0;
			s->ticking = 0;
			if (avr->data[s->tick_step] != s->tick_step0) {
				s->tick_n++;
				s->tick_sum += dt;
				if (dt > s->tick_max) s->tick_max = dt;
			}
		}
		int st = avr_run(avr);
		if (s->profiling && pc / 2 < s->profile_words) s->profile[pc / 2] += avr->cycle - c0;
		if ((op & 0xF800) == 0xB800) {
			int io = ((op >> 5) & 0x30) | (op & 0x0F);
			if (io + 0x20 == R_SPH) s->sp_half = 1;
			if (io + 0x20 == R_SPL) s->sp_half = 0;
		}
		uint16_t sp = avr->data[R_SPL] | (avr->data[R_SPH] << 8);
		if (s->timing && !s->sp_half && sp > s->time_sp) { // it returned
			uint64_t dt = avr->cycle - s->time_t0;
			s->timing = 0;
			s->time_n++;
			s->time_sum += dt;
			if (dt > s->time_max) s->time_max = dt;
		}
		if (!s->sp_half && (sp < s->min_sp || s->min_sp == 0)) { s->min_sp = sp; s->min_sp_pc = avr->pc; }
		if (st == cpu_Done || st == cpu_Crashed) return 1;
	}
	return (addr && avr->data[addr] != value) ? 2 : 0;
}

// Lean runs (on): tb_run no longer watches the stack's depth (tb_min_sp keeps the deepest
// seen before), unless a function is timed or the profile is on.
void tb_lean(tb_sim *s, int on) { s->lean = on; }

// Write an I/O register as the CPU's `out`/`sts` would: the peripheral that owns it sees the
// write (a timer reconfigures itself, for one), as simavr's core does it (sim_core.c,
// _avr_set_r): the register's write handler, then its IRQs. Not an I/O address: nothing.
void tb_io_write(tb_sim *s, uint16_t addr, uint8_t v) {
	avr_t *avr = s->avr;
	if (addr < 32 || addr >= 32 + MAX_IOs) return;
	avr_io_addr_t io = AVR_DATA_TO_IO(addr);
	if (avr->io[io].w.c) avr->io[io].w.c(avr, addr, v, avr->io[io].w.param);
	else avr->data[addr] = v;
	if (avr->io[io].irq) {
		avr_raise_irq(avr->io[io].irq + AVR_IOMEM_IRQ_ALL, v);
		for (int i = 0; i < 8; i++) avr_raise_irq(avr->io[io].irq + i, (v >> i) & 1);
	}
}

uint64_t tb_cycle(tb_sim *s) { return s->avr->cycle; }
// The lowest stack pointer seen by tb_run (0 before any run) and the program counter then.
uint16_t tb_min_sp(tb_sim *s, uint32_t *pc) { *pc = s->min_sp_pc; return s->min_sp; }
uint16_t tb_ramend(tb_sim *s) { return s->avr->ramend; }
uint32_t tb_pc(tb_sim *s) { return s->avr->pc; }
uint16_t tb_sp(tb_sim *s) { return s->avr->data[R_SPL] | (s->avr->data[R_SPH] << 8); }

// Bytes of the data space (registers, I/O, SRAM: 0..=ramend) from `addr`, at most `len`,
// never past its end; how many.
static uint16_t in_data(tb_sim *s, uint16_t addr, uint16_t len) {
	uint32_t size = (uint32_t)s->avr->ramend + 1;
	if (addr >= size) return 0;
	return (uint32_t)addr + len > size ? (uint16_t)(size - addr) : len;
}
uint16_t tb_peek(tb_sim *s, uint16_t addr, uint8_t *buf, uint16_t len) {
	uint16_t n = in_data(s, addr, len);
	memcpy(buf, s->avr->data + addr, n);
	return n;
}
uint16_t tb_poke(tb_sim *s, uint16_t addr, const uint8_t *buf, uint16_t len) {
	uint16_t n = in_data(s, addr, len);
	memcpy(s->avr->data + addr, buf, n);
	return n;
}

// Queue bytes for UART0's input; returns how many were queued.
uint32_t tb_uart_send(tb_sim *s, const uint8_t *buf, uint32_t len) {
	uint32_t n = 0;
	while (n < len && s->in_len < TB_BUF) {
		s->in[(s->in_head + s->in_len) % TB_BUF] = buf[n++];
		s->in_len++;
	}
	if (n && !s->feeding) {
		s->feeding = 1;
		avr_cycle_timer_register(s->avr, s->byte_cycles, feed_uart, s);
	}
	return n;
}
uint32_t tb_uart_pending(tb_sim *s) { return s->in_len; }

// The line's rate for bytes into UART0 (10 bits a byte: 8N1); 9600 baud by default.
void tb_uart_baud(tb_sim *s, uint32_t baud) {
	s->byte_cycles = (uint64_t)s->avr->frequency * 10 / (baud ? baud : 9600);
}

// Take the bytes UART0 sent (up to `cap`); returns how many.
uint32_t tb_uart_take(tb_sim *s, uint8_t *buf, uint32_t cap) {
	uint32_t n = s->out_len < cap ? s->out_len : cap;
	memcpy(buf, s->out, n);
	memmove(s->out, s->out + n, s->out_len - n);
	s->out_len -= n;
	return n;
}

// An analog input, millivolts (AVCC and AREF are 5000 mV).
void tb_adc(tb_sim *s, uint8_t channel, uint32_t millivolts) {
	avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + channel);
	if (irq) avr_raise_irq(irq, millivolts);
}

// Drive an input pin from outside (port 'A'..'D', bit 0..7, level 0/1).
// The pin is then externally driven: a pull-up written later does not override it.
void tb_pin(tb_sim *s, char port, uint8_t bit, uint8_t level) {
	int i = port - 'A';
	if (i < 0 || i > 7 || bit > 7) return;
	s->ext_mask[i] |= 1 << bit;
	s->ext_value[i] = (s->ext_value[i] & ~(1 << bit)) | ((level ? 1 : 0) << bit);
	avr_ioport_external_t e = { .name = port, .mask = s->ext_mask[i], .value = s->ext_value[i] };
	avr_ioctl(s->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(port), &e);
	avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit);
	if (irq) avr_raise_irq(irq, level);
}

// The 74HC595: a rising clock shifts the data pin in (Q0 moves up, the first bit sent ends
// in Q7), a rising latch copies the shift register to the outputs.
static void sr_port(struct avr_irq_t *irq, uint32_t value, void *param) {
	(void)irq;
	tb_sim *s = param;
	uint8_t v = (uint8_t)value, was = s->sr_port_last;
	uint8_t clock = 1 << s->sr_clock, latch = 1 << s->sr_latch;
	if ((v & clock) && !(was & clock)) s->sr_shift = (uint8_t)(s->sr_shift << 1) | ((v >> s->sr_data) & 1);
	if ((v & latch) && !(was & latch)) s->sr_out = s->sr_shift;
	s->sr_port_last = v;
}
// Watch a 74HC595 wired to `port`'s pins `data`, `latch`, `clock`.
void tb_watch_595(tb_sim *s, char port, uint8_t data, uint8_t latch, uint8_t clock) {
	avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_IOPORT_GETIRQ(port), IOPORT_IRQ_PIN_ALL);
	if (!irq || s->sr_on) return;
	s->sr_data = data; s->sr_latch = latch; s->sr_clock = clock; s->sr_on = 1;
	avr_irq_register_notify(irq, sr_port, s);
}
// The 74HC595's outputs (Q0 = bit 0).
uint8_t tb_595(tb_sim *s) { return s->sr_out; }

// Read or write the EEPROM.
int tb_eeprom(tb_sim *s, int write, uint16_t offset, uint8_t *buf, uint32_t len) {
	avr_eeprom_desc_t d = { .ee = buf, .offset = offset, .size = len };
	return avr_ioctl(s->avr, write ? AVR_IOCTL_EEPROM_SET : AVR_IOCTL_EEPROM_GET, &d);
}

// Reset the core (SRAM and EEPROM are kept, as on a real reset). The pins driven from
// outside stay driven: the reset clears the ports' pin registers, and simavr passes an IRQ on
// only when its value changes, so each driven pin is raised through the other level.
void tb_reset(tb_sim *s) {
	avr_reset(s->avr);
	// A step or call cut short by the reset is not timed (it would run on into the boot).
	s->ticking = 0; s->timing = 0;
	s->avr->sleep = no_sleep; // the reset puts simavr's own sleep (a real usleep) back
	apply_level_poll(s); // and the level polling on
	for (int i = 0; i < 8; i++) {
		if (!s->ext_mask[i]) continue;
		char port = (char)('A' + i);
		avr_ioport_external_t e = { .name = port, .mask = s->ext_mask[i], .value = s->ext_value[i] };
		avr_ioctl(s->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(port), &e);
		for (uint8_t bit = 0; bit < 8; bit++) {
			if (!(s->ext_mask[i] & (1 << bit))) continue;
			avr_irq_t *irq = avr_io_getirq(s->avr, AVR_IOCTL_IOPORT_GETIRQ(port), bit);
			uint8_t level = (s->ext_value[i] >> bit) & 1;
			if (irq) { avr_raise_irq(irq, !level); avr_raise_irq(irq, level); }
		}
	}
}
