//! One control tick of the generated C modules, timed in C: each module is compiled with
//! `gcc -O2 -ffp-contract=off` beside a harness that runs its control function over a walk
//! of inputs and reports the median time per tick of 21 batches of 100,000 ticks
//! (`clock_gettime`, monotonic). The two arms (`catheter4`, `two_section_line`) beside
//! `firmware_line`, in the same run.
//!
//! `cargo bench -p arcsynth-tests --bench c_tick`.

use std::process::Command;

use arcsynth_tests::root;

/// The harness for module `name` of `task` inputs and `tendons` outputs, its inputs a walk
/// around the module's first operating point.
fn harness(name: &str, task: usize, tendons: usize) -> String {
    format!(
        r#"#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{name}.h"

static double now(void)
{{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}}

static int cmp(const void *a, const void *b)
{{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}}

int main(void)
{{
    {name}_real eta[64][{task}], eta_r[{task}], u[{tendons}];
    double times[21], sink = 0.0;
    int k, b, i;
    for (k = 0; k < 64; k++) {{
        for (i = 0; i < {task}; i++) {{
            eta[k][i] = {name}_operating_points[0][i] + ({name}_real)(0.0002 * ((k * (i + 3)) % 11));
        }}
    }}
    for (i = 0; i < {task}; i++) eta_r[i] = {name}_operating_points[0][i];
    for (b = 0; b < 21; b++) {{
        double t0 = now();
        for (k = 0; k < 100000; k++) {{
            {name}_control(eta[k & 63], eta_r, u);
            sink += (double)u[0];
        }}
        times[b] = (now() - t0) / 100000.0;
    }}
    qsort(times, 21, sizeof times[0], cmp);
    printf("%.1f %g\n", times[10], sink);
    return 0;
}}
"#
    )
}

fn median_ns(name: &str, task: usize, tendons: usize) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let main = harness(name, task, tendons);
    std::fs::write(d.join("main.c"), main).unwrap();
    let generated = root().join("generated/c");
    let src = generated.join(format!("{name}.c"));
    let out = Command::new("gcc")
        .args([
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            "-D_POSIX_C_SOURCE=199309L",
            "-I",
        ])
        .arg(&generated)
        .arg(d.join("main.c"))
        .arg(&src)
        .arg("-o")
        .arg(d.join("tick"))
        .output()
        .expect("gcc");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(d.join("tick"))
        .output()
        .expect("the harness runs");
    let text = String::from_utf8_lossy(&run.stdout);
    text.split_whitespace().next().unwrap().parse().unwrap()
}

fn main() {
    let line = median_ns("firmware_line", 3, 3);
    for (name, task, tendons, what) in [
        ("firmware_line", 3, 3, "6 rules"),
        ("catheter4", 3, 4, "4 tendons, 6 rules"),
        ("two_section_line", 6, 6, "2 sections, 16 rules"),
    ] {
        let ns = if name == "firmware_line" {
            line
        } else {
            median_ns(name, task, tendons)
        };
        println!(
            "c_tick/{name} f32 ({what}): median {ns:.1} ns per tick over 21 batches of 100,000, {:.2} times firmware_line's",
            ns / line
        );
    }
}
