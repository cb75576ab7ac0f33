"""compare.py BEFORE AFTER: every seeded output of seeded_runs.sh, bit for bit (CSV values
number by number, the wall-clock columns aside; results JSON by value)."""
import csv, hashlib, json, os, sys
before, after = sys.argv[1:3]
TIMING = {"steps_per_s", "elapsed_s"}
def rows(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(f)]
def num(v):
    try:
        x = float(v)
        return "NaN" if x != x else x
    except ValueError: return v
bad = 0
checked = 0
for root, _, files in os.walk(before):
    for name in files:
        b = os.path.join(root, name); rel = os.path.relpath(b, before); a = os.path.join(after, rel)
        if not os.path.exists(a):
            if name.endswith(('.json', '.csv', '.safetensors', '.stdout')) and 'checkpoint' not in name:
                print("missing", rel); bad += 1
            continue
        if name.endswith('.csv'):
            rb, ra = rows(b), rows(a)
            same = len(rb) == len(ra) and all({k: num(v) for k, v in x.items()} == {k: num(v) for k, v in y.items()} for x, y in zip(rb, ra))
        elif name == 'policy.safetensors' or name.endswith('adversary.safetensors'):
            same = open(b, 'rb').read() == open(a, 'rb').read()
        elif name == 'results.json':
            same = json.load(open(b)) == json.load(open(a))
        elif name.endswith('.stdout'):
            # timing words vary; keep the lines that carry results
            keep = lambda p: [l for l in open(p) if ('success_factor' in l or l.startswith('env ') or 'greedy' in l)]
            same = keep(b) == keep(a)
        elif name.endswith('.json') and 'levels' in rel:
            same = json.load(open(b)) == json.load(open(a))
        else:
            continue
        checked += 1
        if not same:
            print("DIFFERS", rel); bad += 1
print(f"{checked} outputs compared, {bad} differ")
sys.exit(1 if bad else 0)
