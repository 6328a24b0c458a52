#!/usr/bin/env python3
"""Why each DDC run of a family fails issue 12's bar, read from the run's own files.

Usage: scripts/explain_failing_runs.py FAMILY_OUT_DIR CONFIG   (e.g. /tmp/eval best)
FAMILY_OUT_DIR is the --out of `ddc_experiment family` (results.json, family_table.md and the
per-run folders <plant>/<config>_seed<N>/). Prints a Markdown table, one row per run that is
slower than its plant's bar or overshoots by more than 10 %, with:
  - the plan's own predicted speed at the end of the horizon at the tick the car first reached
    the target (ddc_<target>kmh_solutions.csv, predicted_last_kmh);
  - the mean one-step prediction error (measured − predicted next speed) while rising;
  - the sign changes of the error after 10 s through a +-2 % band (a limit cycle);
and a class: limit cycle (over 20 s with >= 10 sign changes), steady offset, overshoot (the
plan expected to settle within 10 % of the target, or aimed past it), or slow (in the band and
out again, or a slow rise). The counts per class go to stderr.
"""
import csv
import json
import re
import sys

root=sys.argv[1]; cfg=sys.argv[2]
r=json.load(open(root+'/results.json'))['runs']
bars={}
for line in open(root+'/family_table.md'):
    m=re.match(r'\| (\w+) \| ddc_'+cfg+r' \| [\d.]+ / \S+ \(([\d.]+)\) \| [\d.]+ / \S+ \(([\d.]+)\) \|',line)
    if m: bars[m.group(1)]={5:float(m.group(2)),10:float(m.group(3))}
def rows(p):
    with open(p) as f: return list(csv.DictReader(f))
plants=list(dict.fromkeys(x['plant'] for x in r))
print('| plant | seed @ target | T (bar) [s] | overshoot | plan end speed when the car crossed the target | mean 1-step error while rising | sign changes after 10 s | why |')
print('|---|---|---|---|---|---|---|---|')
counts={}
for plant in plants:
    for x in sorted([x for x in r if x['plant']==plant and x['config']=='ddc_'+cfg],key=lambda x:(x['seed'],x['target_kmh'])):
        tgt=x['target_kmh']; key='t_conv_20_s' if tgt==5 else 't_conv_10_s'; t=x[key]; bar=bars[plant][tgt]
        slow = t is None or t>bar; over=x['overshoot_pct']>10; long_= t is None or t>20
        if not (slow or over): continue
        d=f"{root}/{plant}/{cfg}_seed{x['seed']}"
        run=rows(f"{d}/ddc_{tgt}kmh.csv"); sol=rows(f"{d}/ddc_{tgt}kmh_solutions.csv")
        v=[float(a['velocity_kmh']) for a in run]
        pn=[float(a['predicted_next_kmh']) for a in sol]; pl=[float(a['predicted_last_kmh']) for a in sol]
        cross=next((i for i in range(len(v)) if v[i]>=tgt),None)
        e1=[v[i+1]-pn[i] for i in range(0,(cross or len(v))-1)]
        me1=sum(e1)/len(e1) if e1 else 0
        band=0.02*tgt; last=0; cnt=0
        for e in (a-tgt for a in v[50:]):
            sg=1 if e>band else -1 if e<-band else 0
            if sg and last and sg!=last: cnt+=1
            if sg: last=sg
        vend=sum(v[-25:])/25
        if long_ and cnt>=10: why='limit cycle around the target'
        elif long_ and abs(vend-tgt)>0.05*tgt: why=f'steady offset (last 5 s mean {vend:.2f} km/h): model biased at the settling speed'
        elif long_: why='settles late: slow oscillation decaying past 20 s'
        elif over: why='overshoot: the plan expected to settle, the car went on' if cross is not None and abs(pl[cross]-tgt)<=0.1*tgt else 'overshoot: the plan itself aimed past the target'
        else:
            bw=(0.2 if tgt==5 else 0.1)*tgt
            first_in=next((i*0.2 for i in range(len(v)) if abs(v[i]-tgt)<=bw),None)
            if first_in is not None and t is not None and first_in < t-0.2:
                lo=min(v[int(first_in/0.2):int(t/0.2)+1])
                why=f'slow: in the band at {first_in:.1f} s, out again (down to {lo:.2f} km/h) until {t:.1f} s'
            else:
                why='slow: a slow rise into the band, no overshoot'
        counts[why.split(':')[0]]=counts.get(why.split(':')[0],0)+1
        ts='never' if t is None else f'{t:.2f}'
        pe='-' if cross is None else f'{pl[cross]:.2f}'
        print(f"| {plant} | {x['seed']} @ {tgt} | {ts} ({bar:.2f}) | {x['overshoot_pct']:.1f} % | {pe} | {me1:+.2f} km/h | {cnt} | {why} |")
print(); print(counts, file=sys.stderr)
