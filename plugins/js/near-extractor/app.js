// A fluent extractor in JavaScript: `Near(a, b)` for every ordered pair of distinct objects
// whose centres are closer than the `threshold` setting (metres, default 1.0).
import { log } from 'enact:plugin/log@0.2.0';

let threshold = 1.0;
let layout = null;

function fail(tag, message) {
  // componentize-js returns a thrown error's `payload` as the `err` of a result.
  const e = new Error(message);
  e.payload = { tag, val: message };
  return e;
}

export const fluentExtractor = {
  init(config) {
    const settings = new Map(config);
    for (const key of settings.keys()) {
      if (key !== 'threshold') throw fail('invalid-config', `unknown setting \`${key}\` (known: threshold)`);
    }
    const text = settings.get('threshold') ?? '1.0';
    const value = Number(text);
    if (text.trim() === '' || Number.isNaN(value)) throw fail('invalid-config', `setting \`threshold\` = \`${text}\` is not a number`);
    if (!(value > 0)) throw fail('invalid-config', '`threshold` must be positive');
    threshold = value;
    log('info', `near-extractor (JavaScript): threshold ${threshold} m`);
  },
  declare(vocabulary) {
    for (const name of ['x', 'y']) {
      if (!vocabulary.attributes.includes(name)) throw fail('invalid-input', `the world has no \`${name}\` attribute`);
    }
    const n = vocabulary.objects.length;
    const stride = vocabulary.attributes.length;
    layout = { n, stride, x: vocabulary.attributes.indexOf('x'), y: vocabulary.attributes.indexOf('y') };
    const out = [];
    for (let a = 0; a < n; a++) for (let b = 0; b < n; b++) if (a !== b) out.push({ predicate: 'Near', args: [a, b] });
    return out;
  },
  extract(previous, current) {
    if (layout === null) throw fail('failed', '`extract` called before `declare`');
    const { n, stride, x, y } = layout;
    if (current.length !== n * stride) throw fail('invalid-input', `state has ${current.length} values, the world declares ${n * stride}`);
    const words = [];
    let index = 0;
    for (let a = 0; a < n; a++) {
      for (let b = 0; b < n; b++) {
        if (a === b) continue;
        const dx = current[a * stride + x] - current[b * stride + x];
        const dy = current[a * stride + y] - current[b * stride + y];
        if (Math.hypot(dx, dy) < threshold) {
          while (words.length <= index >> 6) words.push(0n);
          words[index >> 6] |= 1n << BigInt(index & 63);
        }
        index++;
      }
    }
    return words;
  },
};
