
  function submitAnswer(ev, fieldId, ans) {
    var aid = param("assignmentId"), to = param("turkSubmitTo");
    $("assignmentId").value = aid;
    $(fieldId).value = JSON.stringify(ans);
    if (aid === "ASSIGNMENT_ID_NOT_AVAILABLE") { ev.preventDefault(); message("Accept the HIT before submitting."); return; }
    if (to && /^https?:\/\//i.test(to)) { $("hit-form").action = to.replace(/\/+$/, "") + "/mturk/externalSubmit"; return; }
    ev.preventDefault();  // local use: show the answer instead of posting it
    window.tgtAnswer = ans;
    var out = $("local-output"); out.hidden = false; out.textContent = $(fieldId).value;
    message("");
  }
