#!/usr/bin/env python3
# Multiplies every float32 weight of the model's tensors (keys starting `model.`) by (1 + 0.01 N(0, 1)),
# seeded: the "weights with 1% noise" regression.
import json, struct, random, sys
path = sys.argv[1]
b = bytearray(open(path, 'rb').read())
n = struct.unpack('<Q', b[:8])[0]
header = json.loads(b[8:8 + n])
rng = random.Random(48)
base = 8 + n
for key, t in header.items():
    if key == '__metadata__' or not key.startswith('model.') or t['dtype'] != 'F32':
        continue
    lo, hi = t['data_offsets']
    count = (hi - lo) // 4
    vals = struct.unpack_from('<%df' % count, b, base + lo)
    vals = [v * (1.0 + 0.01 * rng.gauss(0.0, 1.0)) for v in vals]
    struct.pack_into('<%df' % count, b, base + lo, *vals)
open(path, 'wb').write(bytes(b))
