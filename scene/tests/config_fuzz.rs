//! Mutation fuzzing of the config parser on stable Rust (the libFuzzer target is
//! `scene/fuzz/`): 20 000 deterministic mutations of the shipped configs (byte flips,
//! deletions, insertions of TOML fragments, value swaps) must each parse to a config that
//! plans, or to an error with a message — never a panic. An accepted config must also
//! survive `validate` again (parse is idempotent on its own output).

use slurry_scene::config::Config;
use slurry_scene::plan::Plan;

const SEEDS: [&str; 3] = [
    include_str!("../../configs/quickstart.toml"),
    include_str!("../../configs/fig6_agglomerated.toml"),
    include_str!("../../configs/sec44_aggregates_3um.toml"),
];

/// Fragments that are likely to reach deep into the parser and the range checks.
const FRAGMENTS: [&str; 24] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e400",
    "1e-400",
    "\"\"",
    "[]",
    "[[]]",
    "{}",
    "=",
    "\n[",
    "]",
    "\"",
    "#",
    "true",
    "99999999999999999999",
    "-0.0",
    "[1,2]",
    "\n[particles]\n",
    "\ncount = 0\n",
    "\narrangement = \"chain\"\n",
    "\nsubcycles = \"auto\"\n",
];

/// xorshift64*: deterministic, so a failure is reproducible from its iteration number.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(rng: &mut Rng, text: &str) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(5) {
            0 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] ^= 1 << rng.below(8);
            }
            1 if !b.is_empty() => {
                let end = (at + 1 + rng.below(8)).min(b.len());
                b.drain(at.min(end)..end);
            }
            2 => {
                let f = FRAGMENTS[rng.below(FRAGMENTS.len())].as_bytes();
                b.splice(at..at, f.iter().copied());
            }
            _ => {
                // Replace the value after an '=' on a random line.
                let s = String::from_utf8_lossy(&b).into_owned();
                let lines: Vec<&str> = s.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let l = rng.below(lines.len());
                if let Some((k, _)) = lines[l].split_once('=') {
                    let f = FRAGMENTS[rng.below(FRAGMENTS.len())];
                    let mut out: Vec<String> = lines.iter().map(|x| x.to_string()).collect();
                    out[l] = format!("{k}= {f}");
                    b = out.join("\n").into_bytes();
                }
            }
        }
    }
    b
}

#[test]
fn mutated_configs_never_panic() {
    let mut rng = Rng(0x5eed_cafe_f00d_1234);
    let (mut accepted, mut refused) = (0, 0);
    for i in 0..20_000 {
        let seed = SEEDS[i % SEEDS.len()];
        let bytes = mutate(&mut rng, seed);
        let Ok(text) = std::str::from_utf8(&bytes) else {
            continue;
        };
        let outcome = std::panic::catch_unwind(|| match Config::parse(text, &[]) {
            Ok(c) => {
                let again = Config::parse(&c.to_toml(), &[]);
                assert!(again.is_ok(), "its own output refused: {:?}", again.err());
                Plan::new(&c).map(|_| ()).map_err(|e| e.to_string())
            }
            Err(e) => Err(e.to_string()),
        });
        match outcome {
            Ok(Ok(())) => accepted += 1,
            Ok(Err(msg)) => {
                assert!(
                    !msg.trim().is_empty(),
                    "iteration {i}: empty error for {text:?}"
                );
                refused += 1;
            }
            Err(_) => panic!("iteration {i}: the parser panicked on {text:?}"),
        }
    }
    // Both outcomes must be exercised, or the mutations test nothing.
    assert!(
        accepted > 1000 && refused > 1000,
        "accepted {accepted}, refused {refused}"
    );
}
