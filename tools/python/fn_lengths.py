#!/usr/bin/env python3
"""Production Rust functions longer than a limit, longest first (docs/ARCHITECTURE.md).

Usage: python3 tools/python/fn_lengths.py [REPO_DIR] [LIMIT=80]

Counts lines from a `fn` line to its closing brace (brace matching, strings and line
comments ignored) over the files git knows, leaving out `#[cfg(test)]` tails, `tests/`
folders, `benches/` and `tests.rs` files.
"""
import re,sys,subprocess,os
root=sys.argv[1] if len(sys.argv)>1 else '.'
limit=int(sys.argv[2]) if len(sys.argv)>2 else 80
files=subprocess.run(['git','-C',root,'ls-files','*.rs'],capture_output=True,text=True).stdout.split()
files+= subprocess.run(['git','-C',root,'ls-files','--others','--exclude-standard','*.rs'],capture_output=True,text=True).stdout.split()
out=[]
for f in files:
    if '/tests/' in f or f.startswith('tests/') or '/benches/' in f or f.endswith('/tests.rs'): continue
    p=os.path.join(root,f)
    if not os.path.isfile(p): continue
    L=open(p).read().split('\n')
    end=len(L)
    for i,l in enumerate(L):
        if l.startswith('#[cfg(test)]'):
            end=i;break
    i=0
    while i<end:
        m=re.match(r'\s*(pub(\([a-z]+\))? )?(const )?(async )?(unsafe )?fn (\w+)',L[i])
        if m and not L[i].strip().endswith(';'):
            name=m.group(6)
            depth=0;started=False;j=i
            while j<end:
                s=re.sub(r'"(\\.|[^"\\])*"','""',L[j]); s=re.sub(r"'(\\.|[^'\\])'","''",s); s=s.split('//')[0]
                for ch in s:
                    if ch=='{': depth+=1;started=True
                    elif ch=='}': depth-=1
                if started and depth==0: break
                if not started and s.strip().endswith(';'): break
                j+=1
            n=j-i+1
            if n>limit: out.append((n,f,name,i+1))
        i+=1
for n,f,name,l in sorted(out,reverse=True): print(f"{n:4d} {f}:{l} {name}")
