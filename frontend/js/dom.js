// el("input", {testid: "x", type: "number", checked: true}, ...children): string values become
// attributes, others (booleans, handlers) properties; `testid` sets data-testid.

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "testid") node.dataset.testid = v;
    else if (k in node && typeof v !== "string") node[k] = v;
    else node.setAttribute(k, v);
  }
  node.append(...children);
  return node;
}
