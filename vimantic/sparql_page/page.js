// The SPARQL page: YASGUI pointed at this service's /sparql, with the packaged example queries.
(function () {
  "use strict";
  const examples = JSON.parse(document.getElementById("example-queries").textContent);
  const endpoint = new URL("/sparql", window.location.href).href;
  const Yasqe = window.Yasgui && window.Yasgui.Yasqe;
  if (Yasqe && Yasqe.defaults && Array.isArray(Yasqe.defaults.autocompleters)) {
    // The class and property completers ask a public vocabulary service; the page talks to this service only.
    Yasqe.defaults.autocompleters = Yasqe.defaults.autocompleters.filter((name) => name !== "class" && name !== "property");
  }
  const yasgui = new window.Yasgui(document.getElementById("yasgui"), {
    requestConfig: { endpoint: endpoint, method: "POST" },
    copyEndpointOnNewTab: true,
    endpointCatalogueOptions: { getData: () => [{ endpoint: endpoint }] },
    persistenceId: "vimantic-sparql",
  });
  const select = document.getElementById("examples");
  examples.forEach((example, index) => {
    const option = document.createElement("option");
    option.value = String(index);
    option.textContent = example.title;
    select.appendChild(option);
  });
  select.addEventListener("change", () => {
    const example = examples[Number(select.value)];
    if (!example) return;
    const tab = yasgui.addTab(true);
    tab.setName(example.name);
    tab.setQuery(example.query);
    select.value = "";
  });
  window.vimanticYasgui = yasgui;
})();
