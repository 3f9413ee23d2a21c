// The service's /v1 API (shared/spec/service.md) as the page uses it. The
// page's requests carry the HttpOnly cookie `GET /?token=` set; errors are
// thrown as ApiError with the service's message.

export class ApiError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

async function call(method, path, body) {
  const init = { method, headers: {}, credentials: 'same-origin' };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const r = await fetch(path, init);
  const text = await r.text();
  let json = null;
  try {
    json = text ? JSON.parse(text) : null;
  } catch {
    json = null;
  }
  if (!r.ok) {
    const msg = (json && json.error) || `${method} ${path}: HTTP ${r.status}`;
    throw new ApiError(r.status, r.status === 401 ? `${msg} — open the page as /?token=TOKEN (the token is in DATA/token)` : msg);
  }
  return json;
}

export const api = {
  checkToml: (text) => call('POST', '/v1/scenarios/check', { scenario_toml: text }),
  checkScenario: (scenario) => call('POST', '/v1/scenarios/check', { scenario }),
  submit: (scenario, scheme) => call('POST', '/v1/plans', { scenario, scheme }),
  job: (id) => call('GET', `/v1/plans/${encodeURIComponent(id)}`),
  cancel: (id) => call('DELETE', `/v1/plans/${encodeURIComponent(id)}`),
  plan: (id) => call('GET', `/v1/plans/${encodeURIComponent(id)}/plan.json`),
  mission: (id) => call('GET', `/v1/plans/${encodeURIComponent(id)}/mission.json`),
  scenarioOf: (id) => call('GET', `/v1/plans/${encodeURIComponent(id)}/scenario`),
  vehicles: () => call('GET', '/v1/vehicles'),
  upload: (name, plan) => call('POST', `/v1/vehicles/${encodeURIComponent(name)}/uploads`, { plan }),
  start: (name) => call('POST', `/v1/vehicles/${encodeURIComponent(name)}/mission/start`),
};

/** The download links of a job's files. */
export function fileUrl(id, file) {
  return `/v1/plans/${encodeURIComponent(id)}/${file}`;
}

/**
 * Follows a Server-Sent Events stream: `handlers[event](data)` for each
 * event; `done()` tells it to stop (the job stream ends after its final
 * state, and EventSource would otherwise reconnect).
 */
export function follow(path, handlers, onError) {
  const es = new EventSource(path, { withCredentials: true });
  for (const [name, fn] of Object.entries(handlers)) {
    es.addEventListener(name, (ev) => {
      let data;
      try {
        data = JSON.parse(ev.data);
      } catch {
        return;
      }
      fn(data, es);
    });
  }
  es.onerror = () => {
    if (es.readyState === EventSource.CLOSED && onError) onError();
  };
  return es;
}
