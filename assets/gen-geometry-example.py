# Generates examples/table-from-geometry.toml from the default: the slip-table springs come from
# four plate elements instead of Table 5.3; everything else is Table 5.10 / 5.11.
import os
here = os.path.dirname(os.path.abspath(__file__))
src = open(os.path.join(here, 'los-alamos-t1000.toml')).read()
table_pairs = {'41','63','74','96','52','85','42','62','84','86','51','53','75','95','21','32','54','65','87','98'}
lines = src.split('\n')
out = []
for ln in lines:
    s = ln.strip()
    if s.startswith('{ nodes = ['):
        a = s.split('"')[1]; b = s.split('"')[3]
        if a+b in table_pairs:
            c = s.split('c = ')[1].split('"')[1]
            if a+b in ('21','32'):
                # driver-bar part of k_21 / k_32 (Table 5.5) stays a listed spring
                out.append(f'  {{ nodes = ["{a}", "{b}"], k = "-8.8521e8 N/m", c = "{c}" }},  # driver bar k^db (Table 5.5); plate part below')
            else:
                out.append(f'  {{ nodes = ["{a}", "{b}"], c = "{c}" }},  # damper only; the spring comes from the plates')
            continue
    out.append(ln)
txt = '\n'.join(out)
txt = txt.replace('title = "Los Alamos T-1000 shaker + Kimball 48in x 48in magnesium slip table (Smith 1994)"',
 'title = "Los Alamos T-1000 + 48in magnesium slip table, table springs derived from the plate geometry"')
hdr = '''# Example: the same assembly as the embedded default, but the slip-table springs are derived from
# the plate itself (thesis 5.2.2): a 48 in square, 2 in magnesium (E = 6.5 Msi, nu = 0.35) with a
# 5/8 in G-10 layer (E = 2.5 Msi, nu = 0.27), as four 24 in square elements, stiffness by the x-only
# reduction of Eq. 2.69 and the layered constant of Eq. 5.4; plate mass 177.2 kg / 4 per element,
# split equally to the corners. Table nodes keep only the driver-bar share of their mass.
# x is the excitation axis: row 1-3 at x = 0 (next to the driver bar), 7-9 at x = 48 in.
'''
txt = hdr + txt
# table node masses: only driver-bar share (0.6 kg per driver-bar node contact: 1, 3 -> 0.6; 2 -> 1.8)
import re
share = {'1':'0.6','2':'1.8','3':'0.6','4':'0','5':'0','6':'0','7':'0','8':'0','9':'0'}
for n,v in share.items():
    txt = re.sub(r'(\[\[node\]\]\nname = "%s"\nmass = )"[0-9.]+ kg"' % n, r'\g<1>"%s kg"' % v, txt)
plates = '''
# The slip plate: four 24 in x 24 in elements (Fig. 5-2), magnesium + G-10 (Eq. 5.4).
'''
coords = {'1':(0,0),'2':(0,24),'3':(0,48),'4':(24,0),'5':(24,24),'6':(24,48),'7':(48,0),'8':(48,24),'9':(48,48)}
for name, ns in [('inboard-left',['1','2','5','4']),('inboard-right',['2','3','6','5']),('outboard-left',['4','5','8','7']),('outboard-right',['5','6','9','8'])]:
    cs = ', '.join(f'["{coords[n][0]} in", "{coords[n][1]} in"]' for n in ns)
    plates += f'''[[plate]]
name = "{name}"
shape = "rectangle"
nodes = [{", ".join('"'+n+'"' for n in ns)}]
corners = [{cs}]
layers = [
  {{ thickness = "2 in", E = "6.5 Msi", nu = 0.35 }},
  {{ thickness = "0.625 in", E = "2.5 Msi", nu = 0.27 }},
]
mass = "44.3 kg"

'''
txt = txt.replace("# The shaker's coil drives", plates + "# The shaker's coil drives")
open(os.path.join(here, '..', 'examples', 'table-from-geometry.toml'), 'w').write(txt)
