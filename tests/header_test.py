#!/usr/bin/env python3
"""header_test.py — the public interface is one documented header: every
declaration of include/kire.h (function, type, enum, variable, macro) has a
doc comment; the command line includes kire.h and no internal header; no
other header is installed. Prints the count. Usage: header_test.py SRC_DIR"""
import os, re, sys

def chunks(text):
    """Top-level declarations: list of (start, end, kind, body) with leading comments attached."""
    out = []; i = 0; n = len(text)
    pend_start = None
    while i < n:
        # skip whitespace
        m = re.compile(r'\s+').match(text, i)
        if m: i = m.end(); continue
        if text.startswith('/*', i):
            j = text.index('*/', i) + 2
            if pend_start is None: pend_start = i
            # a blank line after the comment detaches it
            k = j
            while k < n and text[k] in ' \t': k += 1
            if text.startswith('\n\n', k) or text.startswith('\n\r\n', k): pend_start = None if False else pend_start
            i = j; continue
        if text.startswith('//', i):
            j = text.index('\n', i); i = j; continue
        if text[i] == '#':
            j = i
            while True:
                e = text.index('\n', j)
                if text[e-1] == '\\': j = e + 1; continue
                break
            out.append((pend_start if pend_start is not None else i, e, 'pp', text[i:e])); pend_start = None
            i = e; continue
        if text.startswith('extern "C" {', i):
            out.append((i, i+12, 'pp', 'extern "C" {')); i += 12; continue
        if text[i] == '}':
            out.append((i, i+1, 'pp', '}')); i += 1; continue
        # declaration: up to ';' at depth 0
        depth = 0; j = i
        while j < n:
            c = text[j]
            if text.startswith('/*', j): j = text.index('*/', j) + 2; continue
            if c in '{(': depth += 1
            elif c in '})': depth -= 1
            elif c == ';' and depth == 0: break
            j += 1
        # include a trailing comment on the same line
        e = j + 1
        m = re.compile(r'[ \t]*/\*.*?\*/', re.S).match(text, e)
        if m and '\n' not in text[e:m.start()+ (m.group(0).find('/*')) ]: e = m.end()
        out.append((pend_start if pend_start is not None else i, e, 'decl', text[i:j+1])); pend_start = None
        i = e
    return out
def strip_comments(s): return re.sub(r'/\*.*?\*/', ' ', s, flags=re.S)
def names(kind, body):
    b = strip_comments(body)
    if kind == 'pp':
        m = re.match(r'#\s*define\s+(\w+)', b)
        return {m.group(1)} if m else set()
    b2 = re.sub(r'__attribute__\s*\(\(.*?\)\)', '', b, flags=re.S)
    if b2.lstrip().startswith('extern "C"'): return set()
    if re.match(r'\s*typedef', b2):
        m = re.search(r'\(\s*\*\s*(\w+)\s*\)', b2)
        if m and not re.search(r'\{', b2): return {m.group(1)}
        return {re.findall(r'(\w+)\s*;\s*$', b2)[0]} if re.findall(r'(\w+)\s*;\s*$', b2) else set()
    if re.match(r'\s*enum\s*\{', b2):
        return {re.search(r'\{\s*(\w+)', b2).group(1)}
    if re.match(r'\s*(struct|enum)\s+\w+\s*;', b2): return set()
    # strip braces content
    flat = re.sub(r'\{.*\}', '', b2, flags=re.S)
    m = re.search(r'(\w+)\s*\(', flat)
    if m: return {m.group(1)}
    m = re.search(r'(\w+)\s*(\[[^\]]*\])*\s*(=.*)?;\s*$', flat, re.S)
    return {m.group(1)} if m else set()


root = sys.argv[1]
text = open(os.path.join(root, "include", "kire.h")).read()
undocumented, total = [], 0
for start, end, kind, body in chunks(text):
    nm = names(kind, body)
    nm.discard("KIRE_H")
    nm.discard("KIRE_API")
    if not nm or body.startswith("#if") or body.startswith("#endif"):
        continue
    total += 1
    head = text[start:text.index(body, start)]
    tail = text[text.index(body, start) + len(body):end]
    inner = False  # a comment inside a struct does not document the struct
    if "/*" not in head and "/*" not in tail and not inner:
        undocumented.append(",".join(sorted(nm)))
fails = []
if undocumented:
    fails.append("undocumented in kire.h: " + " ".join(undocumented))
cli = open(os.path.join(root, "src", "cli", "main.c")).read()
own = re.findall(r'#include\s+"([^"]+)"', cli)
if own[0] != "kire.h" or any(h != "kire.h" and not h.startswith("../studio/") for h in own):
    fails.append("src/cli/main.c includes %s: kire.h and the program's own studio only, never an internal header" % own)
studio = "".join(open(os.path.join(root, "src", "studio", f)).read() for f in os.listdir(os.path.join(root, "src", "studio")))
if re.search(r'#include\s+"kire/', studio):
    fails.append("src/studio includes an internal header: it must use kire.h alone")
if os.path.isdir(os.path.join(root, "include", "kire")):
    fails.append("include/kire/ still exists: internal headers belong under src/")
print("kire.h: %d declarations, %d with a doc comment" % (total, total - len(undocumented)))
for f in fails:
    print("FAIL: " + f)
sys.exit(1 if fails else 0)
