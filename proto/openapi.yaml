openapi: 3.1.0
info:
  title: sparseview render service
  version: "1"
  description: |
    Novel views of a piecewise-planar scene from a few uncalibrated photographs, served over HTTP
    by `sparseview serve` (server/README.md). Scenes are uploaded as tar archives of a scene
    directory (proto/scene.md), kept on disk under the data directory and in memory, and rendered
    from seed points (the seeds document of the transfer engine) or from a view specification
    (view.schema.json: between two views directly or rectified, a blend of views, a camera at a
    pose, an orbit) that the server turns into seed points; camera paths of view specifications
    become MP4 fly-bys.

    Errors: every error response is JSON {"error": {"code", "message", "field"}}
    (error.schema.json). Besides the statuses each operation lists, any request can get the
    statuses in x-sparseview-any-route-statuses: 404 unknown path, 405 method not allowed (with an
    Allow header), 413 body above the route's limit, 408 request not received in time (read and
    request timeouts), 431 request header above the limit, 500 internal error.

    Authentication: when the server has a token (--token or SPARSEVIEW_TOKEN), PUT and DELETE need
    "Authorization: Bearer <token>"; everything else stays open. CORS is off unless
    --cors-origin allows an origin; OPTIONS on any API path answers a preflight (204).

    Limits (options of `sparseview serve`): --body-limit (transfer/render bodies, default 1 MiB),
    --upload-limit (PUT, default 256 MiB), --header-limit (16 KiB), --read-timeout (15 s),
    --request-timeout (30 s), --upload-timeout (600 s), --render-queue (32 waiting renders),
    --upload-queue (4 waiting uploads). A full queue answers 503 with Retry-After at once.
    Movies: --movie-limit (frames x width x height, default 400 megapixels) and
    --movie-max-frames (3000); a larger movie is refused with 413 movie_too_large before it is
    queued.

    Request bodies are strict: an unknown field is refused with 400 invalid_input naming it.

    Replicas: several servers may share one data directory (README, "Deploy"); every response
    carries X-Sparseview-Replica, the name of the replica that answered (--replica-name,
    $SPARSEVIEW_REPLICA, else the host name). A scene PUT or deleted on one replica is served by
    the others within about --sync-interval (0.5 s); a load balancer that hashes the path segment
    after /v1/scenes/ keeps each scene on one replica (deploy/nginx/sparseview.conf).
x-sparseview-any-route-statuses: [404, 405, 408, 413, 431, 500]
servers:
  - url: http://127.0.0.1:8080
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
  schemas:
    Error:
      $ref: error.schema.json
    SceneList:
      $ref: scene_list.schema.json
    SceneSummary:
      $ref: scene_summary.schema.json
    Seeds:
      $ref: seeds.schema.json
    RenderRequest:
      $ref: render_request.schema.json
    TransferReport:
      $ref: transfer_report.schema.json
    Health:
      $ref: health.schema.json
    View:
      $ref: view.schema.json
    ViewRequest:
      $ref: view_request.schema.json
    SeedsResponse:
      $ref: seeds_response.schema.json
    MovieRequest:
      $ref: movie_request.schema.json
    Job:
      $ref: job.schema.json
  responses:
    Error:
      description: An error; `code` says which (error.schema.json lists the codes).
      content:
        application/json:
          schema:
            $ref: "#/components/schemas/Error"
    Overloaded:
      description: A queue is full (code overloaded; retry after Retry-After seconds), or the engine is not available in this build or could not start (code engine_unavailable).
      headers:
        Retry-After:
          description: Seconds to wait before retrying (sent with code overloaded only).
          schema:
            type: integer
      content:
        application/json:
          schema:
            $ref: "#/components/schemas/Error"
  parameters:
    name:
      name: name
      in: path
      required: true
      description: Scene name, 1-64 characters of A-Z a-z 0-9 . _ - starting with a letter or digit.
      schema:
        type: string
        pattern: "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$"
paths:
  /:
    get:
      operationId: viewer
      summary: The browser viewer (one HTML page over this API, no external scripts).
      responses:
        '200':
          description: The page.
          content:
            text/html:
              schema:
                type: string
  /healthz:
    get:
      operationId: healthz
      summary: Liveness. The process answers; scenes_loaded says whether start-up loading is done.
      responses:
        '200':
          description: Alive.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Health"
  /readyz:
    get:
      operationId: readyz
      summary: Readiness. Stored scenes are loaded, the render engine (GL context) works, and the server is not draining.
      responses:
        '200':
          description: Ready; checks lists each condition.
          content:
            application/json:
              schema:
                type: object
                required: [ready, checks]
                properties:
                  ready:
                    type: boolean
                  checks:
                    type: object
        '503':
          $ref: "#/components/responses/Error"
  /metrics:
    get:
      operationId: metrics
      summary: Prometheus metrics (text exposition 0.0.4)
      description: Requests by route, method and status; request latency histograms by route; render stage histograms (the Server-Timing stages); scenes stored and loaded; scene memory and its budget; queue depth, busy workers, capacity and rejections per queue; sparseview_renders_in_flight (renders and transfers running or waiting, what the HorizontalPodAutoscaler of deploy/k8s scales on); sparseview_store_syncs_total (re-reads of a store shared with other replicas); connections; accept errors; timeouts.
      responses:
        '200':
          description: The metrics.
          content:
            text/plain:
              schema:
                type: string
  /v1/scenes:
    get:
      operationId: listScenes
      summary: The stored scenes.
      responses:
        '200':
          description: Every stored scene, by name.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SceneList"
  /v1/scenes/{name}:
    parameters:
      - $ref: "#/components/parameters/name"
    get:
      operationId: getScene
      summary: Scene summary - views, points, pairs with their F residuals, triangles, memory.
      responses:
        '200':
          description: The summary.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SceneSummary"
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
    put:
      operationId: putScene
      summary: Store (create or replace) a scene from a tar archive of its directory.
      description: |
        The body is a tar (ustar/GNU/pax) of a scene directory as `sparseview import` and
        `sparseview synth` write it, scene.json at the archive's root and the images beside it as
        the scene names them; make it with `tar -C SCENE_DIR -cf - .`. The scene is extracted,
        validated (the one scene loader), precomputed and published atomically: completely or not
        at all. Absolute paths, "..", links, devices, FIFOs and oversized members are refused;
        images above --max-image-megapixels are refused before decoding.
      security:
        - bearer: []
      requestBody:
        required: true
        content:
          application/x-tar:
            schema:
              type: string
              format: binary
      responses:
        '200':
          description: Replaced an existing scene; the body is its new summary.
          headers:
            Location:
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SceneSummary"
        '201':
          description: Created a new scene; the body is its summary.
          headers:
            Location:
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SceneSummary"
        '202':
          description: The archive holds plain photos (jpg/png/pgm, 2 to 20, no scene.json) - an import job was started (core/photos); poll the job at Location (GET /v1/jobs/{id}); the scene is listed when the job has succeeded.
          headers:
            Location:
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Job"
        '400':
          $ref: "#/components/responses/Error"
        '401':
          $ref: "#/components/responses/Error"
        '413':
          $ref: "#/components/responses/Error"
        '415':
          $ref: "#/components/responses/Error"
        '422':
          $ref: "#/components/responses/Error"
        '503':
          $ref: "#/components/responses/Overloaded"
    delete:
      operationId: deleteScene
      summary: Remove a scene (requests already using it finish on their snapshot).
      security:
        - bearer: []
      responses:
        '204':
          description: Removed.
        '400':
          $ref: "#/components/responses/Error"
        '401':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
  /v1/scenes/{name}/views/{i}/image:
    parameters:
      - $ref: "#/components/parameters/name"
      - name: i
        in: path
        required: true
        description: 0-based view index.
        schema:
          type: integer
          minimum: 0
    get:
      operationId: getViewImage
      summary: A source view's image file as stored (PNG, JPEG or PGM/PPM).
      responses:
        '200':
          description: The image, with its Content-Type and an ETag.
          content:
            image/png:
              schema:
                type: string
                format: binary
            image/jpeg:
              schema:
                type: string
                format: binary
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
  /v1/scenes/{name}/views/{i}/seeds:
    parameters:
      - $ref: "#/components/parameters/name"
      - name: i
        in: path
        required: true
        description: 0-based view index.
        schema:
          type: integer
          minimum: 0
    get:
      operationId: getViewSeeds
      summary: A seeds document for rendering view i from the other views (its own points as seeds, "sources" the other views), to compare a render with the real image.
      responses:
        '200':
          description: The seeds document (body of POST .../transfer and .../render).
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Seeds"
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
  /v1/jobs/{id}:
    parameters:
      - name: id
        in: path
        required: true
        description: The job id, as in the Location header of the 202 that started it.
        schema:
          type: string
    get:
      operationId: getJob
      summary: A background job (photo import) - state, stage, progress fraction, and the result or the error. A job running when the server stopped is failed, never resumed.
      responses:
        '200':
          description: The job.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Job"
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
  /v1/scenes/{name}/transfer:
    parameters:
      - $ref: "#/components/parameters/name"
    post:
      operationId: transfer
      summary: Transfer every scene point into the novel view the seeds define.
      description: The body is the seeds document (seeds.schema.json) with optional sources and method; the answer is the transfer report. A Server-Timing header gives the stages (queue, load, then the engine's).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/Seeds"
      responses:
        '200':
          description: The transfer report.
          headers:
            Server-Timing:
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/TransferReport"
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
        '413':
          $ref: "#/components/responses/Error"
        '415':
          $ref: "#/components/responses/Error"
        '422':
          $ref: "#/components/responses/Error"
        '503':
          $ref: "#/components/responses/Overloaded"
  /v1/scenes/{name}/render:
    parameters:
      - $ref: "#/components/parameters/name"
    post:
      operationId: render
      summary: Render the novel view the seeds or a view specification define.
      description: The body is the seeds document, or a view request with "view" (view.schema.json) instead of "seeds", plus output options (render_request.schema.json; "interactive" true for a frame shown while the user moves). The answer is the image, with a Server-Timing header per stage (queue, load, transfer, plan, draw, readback, encode, total; "cache" when the answer came from the render cache), the render plan's triangle counts (X-Sparseview-Triangles) and the source views drawn (X-Sparseview-Sources). A render is a pure function of the scene version, the request and the renderer, so every answer carries a strong ETag (a hash of exactly those) and Cache-Control no-cache; a request with that tag in If-None-Match is answered 304 without rendering, and a repeated request without it is answered from a bounded in-memory cache (serve --render-cache; counted in /metrics as sparseview_render_cache_requests_total). Rendering changes no state, so the 304 that RFC 9110 gives GET is given to this POST too (where RFC 9110 would answer an unsafe method 412).
      parameters:
        - name: If-None-Match
          in: header
          required: false
          description: ETags of earlier answers (or "*"); when one matches this request's, the answer is 304.
          schema:
            type: string
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/RenderRequest"
      responses:
        '200':
          description: The rendered view.
          headers:
            Server-Timing:
              schema:
                type: string
            X-Sparseview-Triangles:
              description: "The render plan's triangle counts as an RFC 8941 dictionary, the fields of `sparseview render --report`'s triangles object - culled_backfacing, degenerate_dropped, drawn, invalid, order_cycles_broken, replanned, tjunctions, total - e.g. `culled_backfacing=5, degenerate_dropped=0, drawn=254, ...`."
              schema:
                type: string
            X-Sparseview-Sources:
              description: The source views drawn, as an RFC 8941 list of view indices, e.g. `0, 2`.
              schema:
                type: string
            ETag:
              description: Strong entity tag of this answer (32 hex digits in quotes).
              schema:
                type: string
            Cache-Control:
              description: "no-cache: keep it, but revalidate with If-None-Match (the scene can be replaced)."
              schema:
                type: string
          content:
            image/png:
              schema:
                type: string
                format: binary
            image/jpeg:
              schema:
                type: string
                format: binary
        '304':
          description: Not modified - the If-None-Match tag is this request's; no body.
          headers:
            ETag:
              schema:
                type: string
            Cache-Control:
              schema:
                type: string
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
        '413':
          $ref: "#/components/responses/Error"
        '415':
          $ref: "#/components/responses/Error"
        '422':
          $ref: "#/components/responses/Error"
        '503':
          $ref: "#/components/responses/Overloaded"
  /v1/scenes/{name}/seeds:
    parameters:
      - $ref: "#/components/parameters/name"
      - name: sources
        in: query
        required: false
        description: With a photo body only - comma-separated view indices to match the photo against (default all).
        schema:
          type: string
    post:
      operationId: postSeeds
      summary: The seeds document of a view specification (JSON body), with its validity report; or the seeds document that renders the viewpoint of a photo of the scene that is not in it (image body).
      description: "By Content-Type. application/json - the body is a view request (view_request.schema.json) - the view (between two views directly or rectified, a blend, a camera at a pose, an orbit), optionally its size, sources and transfer method. The answer is the seeds document (post it to /transfer or /render as it is) plus its report (the form, the sources chosen and why, the residual of one projective camera fitted to the seeds (0 for a physically valid view), the rectification and self-calibration used, warnings). Camera, orbit and rectified views need the scene's self-calibration (GET /v1/scenes/{name} self_calibration); where it failed, or a pair cannot be rectified (an epipole inside an image, a mirrored rectification), the answer is 422 with the reason. image/jpeg, image/png, image/x-portable-graymap - the body is a photo of the scene that is not in it (core/photos); its features are matched to the sources (?sources=0,2, default all) and verified by the epipolar geometry, and the answer is the seeds document of its viewpoint; refused (422) when the photo does not show the scene."
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/ViewRequest"
          image/jpeg:
            schema:
              type: string
              format: binary
          image/png:
            schema:
              type: string
              format: binary
          image/x-portable-graymap:
            schema:
              type: string
              format: binary
      responses:
        '200':
          description: A view request - the seeds document and its report; a photo - the seeds document.
          headers:
            Server-Timing:
              schema:
                type: string
          content:
            application/json:
              schema:
                oneOf:
                  - $ref: "#/components/schemas/SeedsResponse"
                  - $ref: "#/components/schemas/Seeds"
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
        '413':
          $ref: "#/components/responses/Error"
        '415':
          $ref: "#/components/responses/Error"
        '422':
          $ref: "#/components/responses/Error"
        '503':
          $ref: "#/components/responses/Overloaded"
  /v1/scenes/{name}/movie:
    parameters:
      - $ref: "#/components/parameters/name"
    post:
      operationId: postMovie
      summary: An MP4 fly-by along a camera path of view specifications.
      description: The body is a camera path (movie_request.schema.json) - keyframes of view specifications at times in seconds, the size and fps. Every frame is rendered like a render request and the movie is encoded as H.264 (High profile, yuv420p) in MP4 with the index first (faststart), which browsers play. The movie is rendered on one render worker before the answer starts; one larger than --movie-limit megapixels (frames x width x height) or --movie-max-frames frames is refused at once with 413 movie_too_large (it is not run as a job). A frame that cannot be made is 422 naming the frame and its keyframes.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/MovieRequest"
      responses:
        '200':
          description: The movie.
          headers:
            Server-Timing:
              description: Stages summed over the frames (queue, load, seeds, plan, draw, encode, total).
              schema:
                type: string
            X-Sparseview-Sources:
              description: The source views every frame was rendered from, as an RFC 8941 list.
              schema:
                type: string
            X-Sparseview-Frames:
              description: The number of frames.
              schema:
                type: integer
          content:
            video/mp4:
              schema:
                type: string
                format: binary
        '400':
          $ref: "#/components/responses/Error"
        '404':
          $ref: "#/components/responses/Error"
        '413':
          $ref: "#/components/responses/Error"
        '415':
          $ref: "#/components/responses/Error"
        '422':
          $ref: "#/components/responses/Error"
        '503':
          $ref: "#/components/responses/Overloaded"
