// Reference stagger offsets from GSAP itself, for tests/test_stagger.py.
//
//   npm install gsap && node tests/data/gsap_distribute.mjs > tests/data/gsap_distribute.json
//
// gsap.utils.distribute is the function behind GSAP's `stagger`: for each list length,
// `from` and `each` / `amount`, the offset of every member (GSAP rounds to 1e-7; its
// `random` uses Math.random, so it is not sampled here).
import gsap from "gsap";
import { createRequire } from "module";

const require = createRequire(import.meta.url);
const version = require("gsap/package.json").version;
const cases = [];
for (const n of [1, 2, 3, 5, 8]) {
  const targets = Array.from({ length: n }, (_, i) => ({ i }));
  for (const from of ["start", "end", "center", "edges"]) {
    for (const spread of [{ each: 0.1 }, { amount: 0.6 }]) {
      const f = gsap.utils.distribute({ ...spread, from });
      cases.push({ n, from, ...spread, offsets: targets.map((t, i) => f(i, t, targets)) });
    }
  }
}
console.log(JSON.stringify({ gsap: version, cases }, null, 1));
