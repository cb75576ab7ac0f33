# The tables of BENCHMARKS.md, "Agents that remember", "A reward that does not pay for
# dawdling" and "A dead end in the way": summary.py OUT_DIR [ARM_A ARM_B] (the folder
# arm.sh wrote; with two arms, also A − B on the hard levels sampled, with Welch's 95 %
# interval and a two-sided permutation p-value over the seeds).
import json,os,glob,collections,math,random,re
import sys
R=sys.argv[1]
hard=['u_trap','dense_small','zigzag','trap_deep','rooms_two_doors','maze_serpentine']
def lv(p):
    r=json.load(open(p)); return {l['file'].replace('.json',''):(l['successes'],l['episodes']) for l in r['levels']}
arms=collections.defaultdict(list)
for d in sorted(glob.glob(R+'/*-s*')):
    if not re.search(r'-s[0-9]+$',d) or not os.path.exists(d+'/done'): continue
    name=os.path.basename(d); arm,seed=name.rsplit('-s',1)
    S=lv(d+'/levels/results.json'); SS=lv(d+'/levels_sampled/results.json'); H=lv(d+'/levels_held_out/results.json'); HS=lv(d+'/levels_held_out_sampled/results.json')
    m=open(d+'/run/protagonist/metrics.csv').read().strip().splitlines()[-1].split(',')
    arms[arm].append(dict(seed=int(seed), suite=sum(v[0] for v in S.values()), n=len(S), utrap=S['u_trap'][0],
      hard=sum(S[k][0] for k in hard), hards=sum(SS[k][0] for k in hard)/sum(SS[k][1] for k in hard),
      suites=sum(v[0] for v in SS.values())/sum(v[1] for v in SS.values()),
      held=sum(v[0] for v in H.values()), helds=sum(v[0] for v in HS.values())/sum(v[1] for v in HS.values()),
      train_sf=float(m[5]), sps=float(m[9]), levels={k:SS[k][0] for k in hard}))
# Student's t, two-sided 95 %, by degrees of freedom (30 and above: 2.042 down to 1.96).
T95=[None,12.706,4.303,3.182,2.776,2.571,2.447,2.365,2.306,2.262,2.228,2.201,2.179,2.160,2.145,
     2.131,2.120,2.110,2.101,2.093,2.086,2.080,2.074,2.069,2.064,2.060,2.056,2.052,2.048,2.045,2.042]
def t95(df): return T95[min(int(df),30)]
def var(xs):
    m=sum(xs)/len(xs); return sum((x-m)**2 for x in xs)/(len(xs)-1)
def ci(xs):
    n=len(xs); m=sum(xs)/n
    if n<2: return m,None
    return m,t95(n-1)*math.sqrt(var(xs)/n)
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

if len(sys.argv)==4:
    a,b=([r['hards'] for r in arms[k]] for k in sys.argv[2:4])
    d=sum(a)/len(a)-sum(b)/len(b)
    va,vb=var(a)/len(a),var(b)/len(b)
    df=(va+vb)**2/(va**2/(len(a)-1)+vb**2/(len(b)-1))
    both=a+b; rng=random.Random(0); extreme=0; draws=20000
    for _ in range(draws):
        rng.shuffle(both); x,y=both[:len(a)],both[len(a):]
        extreme+=abs(sum(x)/len(x)-sum(y)/len(y))>=abs(d)-1e-12
    print(f"{sys.argv[2]} − {sys.argv[3]}, hard levels sampled: {d*100:+.1f} points, Welch 95 % "
          f"± {t95(df)*math.sqrt(va+vb)*100:.1f} (df {df:.1f}), permutation p = {extreme/draws:.3f}")
