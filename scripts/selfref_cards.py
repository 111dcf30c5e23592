"""The "Self reference" section of public/models/{default,cmu}/MODEL_CARD.md, written from the committed held-out
reports (docs/results/report-heldout-selfref-*.json, `npm run evaluate`, commands in the section) and the
shipping-rule results (docs/results/rule-selfref-*.json, scripts/shipping_rule.py).

    .venv/bin/python scripts/selfref_cards.py     (from the repository root; rewrites the section in place)
"""

import json
import sys

sys.path.insert(0, ".")
from training.selfref_graph import card_with_section
R = 'docs/results/report-heldout-selfref-'


def f(x, d=3):
    """A number for the card: 3 significant digits, '-' for none."""
    if x is None:
        return '-'
    if x == 0:
        return '0'
    return f'{x:.{d}g}'


def summary(name):
    r = json.load(open(R + name + '.json'))
    return r['methods']['tdcn'], r['methods']['copy']
def table(plain, sr):
    (p, c), (s, _) = summary(plain), summary(sr)
    rows = [('foot skate cm/s', 'foot_skate_cm_s'), ('feet below floor frac', 'foot_below_floor_frac'),
            ('MSE_h short', 'mse_h_short'), ('MSE_h long', 'mse_h_long'), ('uniform-scale err (H)', 'uniform_scale_err'),
            ('cycle err (H)', 'cycle_err'), ('smoothness', 'smoothness'), ('self-penetration cm', 'self_penetration_cm'),
            ('frames penetrating', 'self_penetration_frac'), ('hand-contact err (hip heights)', 'hand_contact_err')]
    out = ['| held-out, 600 frames | plain graph | self-referenced | copy |', '|---|---|---|---|']
    for label, k in rows:
        out.append(f'| {label} | {f(p[k])} | {f(s[k])} | {f(c[k])} |')
    for lim in ('left_arm', 'right_arm'):
        pu, su, cu = (m['bone_direction']['uniform'][lim] for m in (p, s, c))
        out.append(f'| {lim.replace("_", " ")} direction vs source, deg, source proportions (mean / max) | {f(pu["mean_deg"])} / {f(pu["max_deg"])} | {f(su["mean_deg"])} / {f(su["max_deg"])} | {f(cu["mean_deg"])} / {f(cu["max_deg"])} |')
    for n in (75, 40):
        (p2, c2), (s2, _) = summary(f'{plain}-{n}'), summary(f'{sr}-{n}')
        out.append(f'| clips cut to {n} frames: foot skate cm/s | {f(p2["foot_skate_cm_s"])} | {f(s2["foot_skate_cm_s"])} | {f(c2["foot_skate_cm_s"])} |')
        out.append(f'| clips cut to {n} frames: MSE_h short / long | {f(p2["mse_h_short"])} / {f(p2["mse_h_long"])} | {f(s2["mse_h_short"])} / {f(s2["mse_h_long"])} | 0 / 0 |')
    return '\n'.join(out)
for bundle, plain, sr in (('default', 'default', 'default-sr'), ('cmu', 'cmu', 'cmu-sr')):
    rule = json.load(open(f'docs/results/rule-selfref-{bundle}.json'))
    met = {k: v['met'] for k, v in rule['results'].items()}
    fig = ('Measured with the same command for both graphs, `npm run evaluate -- --sources EVALSET --methods tdcn,copy '
           '--targets presets --max-frames 600 --model DIR` (EVALSET: `python -m training evalset --config '
           'training/configs/cpu.json --per-pattern 1 --skip Boxing_Toes.bvh --skip \'dataset-1_dance-short_*\'`, the 8 '
           'held-out clips of scripts/heldout-eval.sh; 63 clip x preset pairs; `--max-frames 75` and `40` for the short '
           f'clips): docs/results/report-heldout-selfref-{plain}*.json (plain graph) and -{sr}*.json.\n\n'
           + table(plain, sr) +
           f'\n\nShipping rule (scripts/shipping_rule.py, docs/results/rule-selfref-{bundle}.md): plain {met[plain]} of 6, '
           f'self-referenced {met[sr]} of 6. The "Validation metrics" and "The shipping rule" sections below are the '
           'plain graph\'s, measured before self reference was added.')
    if bundle == 'default':
        rows = [x for x in json.load(open(R + plain + '.json'))['clips'] if x['kind'] == 'uniform' and x['method'] == 'tdcn']
        at30 = max(max(x['bone_dir_left_arm_max_deg'], x['bone_dir_right_arm_max_deg']) for x in rows if x['fps'] == 30)
        fig += (' The plain graph\'s largest arm angles onto the source\'s proportions come from the 120 fps CMU clips '
                '(its output resampled back to 120 fps on fast frames); on the 30 fps clips its largest is '
                f'{f(at30)} degrees. The self-referenced bundle resamples its correction instead (src/model/correction.ts).')
    path = f'public/models/{bundle}/MODEL_CARD.md'
    meta = json.load(open(f'public/models/{bundle}/model.json'))
    rep = {'maxAbsDiff': meta['onnx']['selfReferenceParityMaxAbsDiff'], 'identityMaxAbsDiff': 0.0}
    text = open(path).read()
    open(path, 'w').write(card_with_section(text, rep, fig))
print('ok')
