# The study's success rate with drapes-11 (retry under a 15 cm/s speed limit) and patterns-4
# (box-mesh check), composed from runs that are byte-for-byte what the pipeline would do:
#  - drapes that passed GarmentCodeData's checks in the study: unchanged (no retry happens);
#  - drapes that failed: the retry's result (redrape example, max_velocity=15), kept when it
#    passes and the two attempts together stay within the 400 s limit;
#  - drapes over the time limit in the study: failures (a retry would start after 400 s);
#  - designs 32, 151, 158 (redrawn by patterns-4): their new drapes, from the real runner.
#
# usage: compose_study.py <study dataset> <dataset with the redrawn designs' drapes>
#        <dataset with the patterns-4 patterns> <folder of redrape logs>... [-v]
# (redrape logs: `--example redrape -- <study dataset> <sample> max_velocity=15`, one
# <sample>.log each, run two at a time with one thread each, as the study)
import pyarrow.parquet as pq, collections, re, glob, os, sys, json
args=[a for a in sys.argv[1:] if a!='-v']
S, N3, PAT = args[0], args[1], args[2]; LOGS=args[3:]; LIMIT=400.0
des={r['sample_id']:r for r in pq.read_table(S+'/patterns/designs.parquet').to_pylist()}
for r in pq.read_table(PAT+'/patterns/designs.parquet').to_pylist():
    if r['sample_id'] in ('design_00032','design_00151','design_00158'): des[r['sample_id']]=r
study={r['sample_id']:r for r in pq.read_table(S+'/drapes/drapes.parquet').to_pylist()}
new3={r['sample_id']:r for r in pq.read_table(N3+'/drapes/drapes.parquet').to_pylist()} if os.path.exists(N3+'/drapes/drapes.parquet') else {}
retry={}
for f in [f for d in LOGS for f in glob.glob(d+'/*.log')]:
    m=re.search(r'(\w+) after (\d+) frames, ([\d.]+) s .*: body (\d+), self (\d+)', open(f).read())
    if m: retry[os.path.basename(f)[:-4]]=(m[1]=='Static',int(m[2]),float(m[3]),int(m[4]),int(m[5]))
def ok(static,b,s): return static and b<=35 and s<=300
by=collections.defaultdict(collections.Counter); fails=[]
ids=[f'design_{i:05d}_{b}' for i in range(300) for b in ('mean','random')]
for sid in ids:
    d=sid.rsplit('_',1)[0]; t=des[d]['garment_type']
    if d in ('design_00032','design_00151','design_00158'):
        r=new3.get(sid)
        if r is None: res=('missing',); good=False
        else:
            good=ok(r['status']=='static',r['body_intersections'],r['self_intersections'])
            res=('new design', r['attempts'], r['status'], r['body_intersections'], r['self_intersections'], round(r['time_s']))
    elif sid not in study: good=False; res=('timeout',)
    else:
        r=study[sid]; t1=r['time_s']
        if ok(r['status']=='static',r['body_intersections'],r['self_intersections']): good=True; res=('first',)
        elif sid in retry:
            st,fr,t2,b,s=retry[sid]; good=ok(st,b,s) and t1+t2<=LIMIT
            res=('retry', 'static' if st else 'not_static', b, s, round(t1), round(t2), 'over time' if ok(st,b,s) and t1+t2>LIMIT else '')
        else: good=False; res=('not retried',)
    for k in (t,'all'):
        c=by[k]; c['n']+=1; c['ok']+=good; c['retried_ok']+=good and res[0]=='retry'
    if not good:
        fails.append((sid,t)+res)
        r=study.get(sid)
        c=by[t]; ca=by['all']
        for c in (by[t],by['all']):
            if r is None: c['time']+=1
            else:
                c['ns']+=r['status']!='static'; c['b']+=r['body_intersections']>35; c['s']+=r['self_intersections']>300
print('| garment type | drapes | succeed | rate | on the second attempt | not static | body > 35 | self > 300 | over time limit |')
print('|---|---:|---:|---:|---:|---:|---:|---:|---:|')
for k in sorted(by,key=lambda x:(x=='all',x)):
    c=by[k]; print(f"| {k} | {c['n']} | {c['ok']} | {100*c['ok']/c['n']:.1f} % | {c['retried_ok']} | {c['ns']} | {c['b']} | {c['s']} | {c['time']} |")
if '-v' in sys.argv:
    for f in fails: print(*f, sep='\t')
