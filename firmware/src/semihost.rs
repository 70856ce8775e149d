//! What every example firmware ends with: the last line over semihosting and QEMU's exit
//! code, and the panic handler (a panic exits with failure).

use cortex_m_semihosting::{debug, hprintln};

/// Prints `done <ticks>` and exits QEMU with success.
pub fn finish(ticks: usize) -> ! {
    hprintln!("done {}", ticks);
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::nop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::nop();
    }
}
