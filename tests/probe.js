// Injected by tests/browser.py: records errors, then reports on load through document.title.
window.__errs = [];
window.addEventListener("error", function (e) {
  var t = e.target;
  if (t && t !== window && t.tagName) { __errs.push("resource failed: " + t.tagName + " " + (t.alt || "").slice(0, 60)); }
  else { __errs.push("script error: " + e.message); }
}, true);
var __ce = console.error;
console.error = function () { __errs.push("console.error: " + Array.prototype.join.call(arguments, " ")); __ce.apply(console, arguments); };
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).map(function (i) { return i.alt.slice(0, 80); });
  var txt = function (sel) { return Array.prototype.map.call(document.querySelectorAll(sel), function (n) { return n.textContent.trim(); }); };
  var out = {images: imgs.length, bad_images: bad, errors: __errs, headings: txt("h1, h2, h3"), th: txt("th"), td: txt("td"),
             viewport: !!document.querySelector('meta[name="viewport"]'), toc: !!document.querySelector("nav.toc"),
             scripts: document.querySelectorAll("script").length,
             overflow: document.documentElement.scrollWidth > document.documentElement.clientWidth + 1,
             inner_width: window.innerWidth, scroll_width: document.documentElement.scrollWidth,
             header_width: Math.max.apply(null, Array.prototype.map.call(document.querySelectorAll("header, header *"),
               function (n) { return n.getBoundingClientRect().right; }).concat([0])),
             ref_cells: Array.prototype.map.call(document.querySelectorAll("th.ref, td.ref"), function (n) {
               var r = n.getBoundingClientRect(), box = n.closest(".tablewrap"), b = box ? box.getBoundingClientRect() : r;
               return {left: r.left, right: r.right, box_left: b.left, box_right: b.right,
                       box_scrolls: box ? getComputedStyle(box).overflowX : ""}; })};
  // In a narrow frame (tests/browser.py, phone widths) the report goes to the page around it.
  (window.parent !== window ? window.parent.document : document).title = "PROBE:" + JSON.stringify(out);
});
