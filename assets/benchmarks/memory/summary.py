# The tables of BENCHMARKS.md, "Agents that remember" and "A reward that does not pay for
# dawdling": summary.py OUT_DIR (the folder arm.sh wrote).
import json,os,glob,collections,math
import sys
R=sys.argv[1]
hard=['u_trap','dense_small','zigzag','trap_deep','rooms_two_doors','maze_serpentine']
def lv(p):
    r=json.load(open(p)); return {l['file'].replace('.json',''):(l['successes'],l['episodes']) for l in r['levels']}
arms=collections.defaultdict(list)
for d in sorted(glob.glob(R+'/*-s[0-9]')):
    if not os.path.exists(d+'/done'): continue
    name=os.path.basename(d); arm,seed=name.rsplit('-s',1)
    S=lv(d+'/levels/results.json'); SS=lv(d+'/levels_sampled/results.json'); H=lv(d+'/levels_held_out/results.json'); HS=lv(d+'/levels_held_out_sampled/results.json')
    m=open(d+'/run/protagonist/metrics.csv').read().strip().splitlines()[-1].split(',')
    arms[arm].append(dict(seed=int(seed), suite=sum(v[0] for v in S.values()), n=len(S), utrap=S['u_trap'][0],
      hard=sum(S[k][0] for k in hard), hards=sum(SS[k][0] for k in hard)/sum(SS[k][1] for k in hard),
      suites=sum(v[0] for v in SS.values())/sum(v[1] for v in SS.values()),
      held=sum(v[0] for v in H.values()), helds=sum(v[0] for v in HS.values())/sum(v[1] for v in HS.values()),
      train_sf=float(m[5]), sps=float(m[9]), levels={k:SS[k][0] for k in hard}))
def ci(xs):
    n=len(xs); m=sum(xs)/n
    if n<2: return m,None
    sd=math.sqrt(sum((x-m)**2 for x in xs)/(n-1)); t={2:12.706,3:4.303,4:3.182,5:2.776,6:2.571}[n]
    return m,t*sd/math.sqrt(n)
print("| arm | seeds | suite greedy (of 17) | u_trap greedy | hard levels greedy (of 6) | hard levels sampled ×20 | suite sampled ×20 | held-out greedy (of 3) | held-out sampled ×20 | last training SF |")
print("| --- | ---: | --- | --- | --- | --- | --- | --- | --- | --- |")
for arm,rs in arms.items():
    rs.sort(key=lambda r:r['seed'])
    def f(k,pct=False):
        m,h=ci([r[k] for r in rs])
        if pct: return f"{m*100:.1f} %"+("" if h is None else f" ± {h*100:.1f}")
        return f"{m:.2f}"+("" if h is None else f" ± {h:.2f}")
    print(f"| {arm} | {len(rs)} | {f('suite')} | {sum(r['utrap'] for r in rs)}/{len(rs)} | {f('hard')} | {f('hards',True)} | {f('suites',True)} | {f('held')} | {f('helds',True)} | {f('train_sf')} |")
print()
for arm,rs in arms.items():
    tot=collections.Counter()
    for r in rs: tot.update(r['levels'])
    print(arm, dict(tot), "of", 20*len(rs))
