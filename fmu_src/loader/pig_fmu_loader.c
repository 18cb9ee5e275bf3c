/*
 * pig-transit FMU loader: makes a pythonfmu FMU self-sufficient in any FMI 2.0 host on Linux.
 *
 * pythonfmu's library (renamed binaries/linux64/<model>_py.so by the build) embeds CPython but
 * is not linked against libpython. This library takes its place as binaries/linux64/<model>.so.
 * In fmi2Instantiate it
 *   - refuses NULL arguments pythonfmu would crash on, Model Exchange, and an fmuGUID other than
 *     the guid of the FMU's modelDescription.xml (see "the GUID check" below);
 *   - does nothing to Python when an interpreter already runs in the process (fmpy, libcosimpy);
 *   - otherwise reads resources/python.cfg (written at build time), checks every recorded path,
 *     dlopens the recorded libpython RTLD_NOW | RTLD_GLOBAL, starts the interpreter with
 *     PYTHONHOME and PYTHONPATH set only for the start (the host's values are restored), checks
 *     that numpy and pythonfmu import, and releases the GIL;
 *   - then dlopens <model>_py.so and forwards every fmi2* call to it (answering fmi2Error, not
 *     pythonfmu's fmi2Fatal, for a refused call the instance survives: see FORWARD_REFUSAL), after
 *     refusing with fmi2Error the NULL arguments pythonfmu would dereference (see "NULL arguments");
 *     the host holds the loader's instance, which keeps its logger for those refusals.
 * Starting Python is serialised (an flock on the libpython file), so hosts may instantiate FMUs
 * from several threads. The interpreter it starts is never finalised and <model>_py.so and this library
 * are never unloaded (RTLD_NODELETE): the host's process exit does not run Python's teardown, and the
 * loader empties pythonfmu's global PyState before pythonfmu's exit handlers (see release_py_state).
 *
 * Overrides for a relocated install (each replaces the recorded value):
 *   PIG_TRANSIT_LIBPYTHON   the shared libpython
 *   PIG_TRANSIT_PYTHONHOME  the interpreter's home (prefix holding lib/pythonX.Y)
 *   PIG_TRANSIT_PYTHONPATH  ':'-separated folders holding numpy, pythonfmu and the project
 * When a path is missing or unusable, fmi2Instantiate returns NULL and the reason, naming the
 * path and the fix, goes to the host's logger and to stderr.
 *
 * No Python or FMI headers: the few declarations needed are below. dl* functions are bound to
 * their oldest x86_64 version so the glibc floor stays at 2.2.5.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <unistd.h>

#if defined(__x86_64__) && !defined(PIG_NO_SYMVER)
__asm__(".symver dlopen,dlopen@GLIBC_2.2.5");
__asm__(".symver dlsym,dlsym@GLIBC_2.2.5");
__asm__(".symver dlerror,dlerror@GLIBC_2.2.5");
__asm__(".symver dladdr,dladdr@GLIBC_2.2.5");
__asm__(".symver memcpy,memcpy@GLIBC_2.2.5");
#endif

#define EXPORT __attribute__((visibility("default")))

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef int fmi2StatusKind;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define MSG_LEN 2048
#define PATH_LEN 4096

struct config {
    char libpython[PATH_LEN];
    char home[PATH_LEN];
    char path[PATH_LEN];
    char version[32];
};

static void *real_lib; /* <model>_py.so, loaded once, never unloaded */
static volatile int start_lock; /* held while one thread starts Python and loads real_lib */
static int live_instances;       /* made and not yet freed; changed under start_lock */

/* Log at `status` to the host's logger (when it gave one) and, unless the status is fmi2OK (a debug
 * message), to stderr. The logger is variadic and its message a format string: every '%' is
 * replaced, and nothing but the message is passed. */
static void log_as(const fmi2CallbackFunctions *f, fmi2String instance, fmi2Status status, const char *fmt, ...)
{
    char msg[MSG_LEN];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (char *p = msg; *p; ++p)
        if (*p == '%')
            *p = ' ';
    if (status != fmi2OK) {
        fprintf(stderr, "%s: %s\n", instance ? instance : "pig-transit FMU", msg);
        fflush(stderr);
    }
    if (f && f->logger)
        f->logger(f->componentEnvironment, instance, status,
                  status == fmi2OK ? "logAll" : status == fmi2Warning ? "logStatusWarning" : "logStatusError", msg);
}

#define report(f, instance, ...) log_as(f, instance, fmi2Error, __VA_ARGS__)

static const char *fix_hint(void)
{
    return "Fix: rebuild the FMU on this machine (python build_fmu.py, or pig-transit export-ssp), "
           "or point PIG_TRANSIT_LIBPYTHON, PIG_TRANSIT_PYTHONHOME and PIG_TRANSIT_PYTHONPATH at a "
           "Python that has numpy and pythonfmu (pig-transit fmu-env prints them)";
}

/* Folder of this library (binaries/linux64), without the trailing slash; 0 on failure. */
static int own_path(char *out, size_t n)
{
    Dl_info info;
    if (!dladdr((void *)&own_path, &info) || !info.dli_fname)
        return 0;
    if (strlen(info.dli_fname) >= n)
        return 0;
    strcpy(out, info.dli_fname);
    return 1;
}

static void set_value(struct config *c, const char *key, const char *value)
{
    char *dst = NULL;
    size_t n = PATH_LEN;
    if (!strcmp(key, "libpython")) dst = c->libpython;
    else if (!strcmp(key, "home")) dst = c->home;
    else if (!strcmp(key, "path")) dst = c->path;
    else if (!strcmp(key, "version")) { dst = c->version; n = sizeof c->version; }
    if (dst && strlen(value) < n)
        strcpy(dst, value);
}

/* Read "key = value" lines; returns 0 if the file cannot be read. */
static int read_config(const char *file, struct config *c)
{
    char line[PATH_LEN + 64];
    FILE *fp = fopen(file, "r");
    if (!fp)
        return 0;
    while (fgets(line, sizeof line, fp)) {
        char *eq = strchr(line, '=');
        if (line[0] == '#' || !eq)
            continue;
        char *end = eq;
        while (end > line && (end[-1] == ' ' || end[-1] == '\t')) --end;
        *end = '\0';
        char *value = eq + 1;
        while (*value == ' ' || *value == '\t') ++value;
        size_t len = strlen(value);
        while (len && (value[len - 1] == '\n' || value[len - 1] == '\r' || value[len - 1] == ' ')) value[--len] = '\0';
        set_value(c, line, value);
    }
    fclose(fp);
    return 1;
}

static void override(char *dst, const char *var)
{
    const char *v = getenv(var);
    if (v && *v && strlen(v) < PATH_LEN)
        strcpy(dst, v);
}

static int is_file(const char *dir, const char *rel)
{
    char p[PATH_LEN * 2];
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    return access(p, R_OK) == 0;
}

/* Every path of the config usable, or 0 after reporting which is not. */
static int check_config(const struct config *c, const char *cfg, const fmi2CallbackFunctions *f, fmi2String inst)
{
    char std[64];
    if (!c->libpython[0] || !c->home[0] || !c->path[0] || !c->version[0]) {
        report(f, inst, "python.cfg %s lacks libpython, home, path or version. %s", cfg, fix_hint());
        return 0;
    }
    if (access(c->libpython, R_OK) != 0) {
        report(f, inst, "libpython %s (PIG_TRANSIT_LIBPYTHON) does not exist. %s", c->libpython, fix_hint());
        return 0;
    }
    snprintf(std, sizeof std, "lib/python%s/encodings/__init__.py", c->version);
    if (!is_file(c->home, std)) {
        report(f, inst, "Python home %s (PIG_TRANSIT_PYTHONHOME) has no standard library %s. %s",
               c->home, std, fix_hint());
        return 0;
    }
    char paths[PATH_LEN];
    strcpy(paths, c->path);
    for (char *dir = strtok(paths, ":"); dir; dir = strtok(NULL, ":"))
        if (is_file(dir, "numpy/__init__.py"))
            return 1;
    report(f, inst, "no numpy in the Python path %s (PIG_TRANSIT_PYTHONPATH). %s", c->path, fix_hint());
    return 0;
}

static void swap_env(const char *name, const char *value, char **saved)
{
    const char *old = getenv(name);
    *saved = old ? strdup(old) : NULL;
    setenv(name, value, 1);
}

static void restore_env(const char *name, char *saved)
{
    if (saved) {
        setenv(name, saved, 1);
        free(saved);
    } else {
        unsetenv(name);
    }
}

typedef int (*int_void)(void);
typedef void (*void_int)(int);
typedef void *(*ptr_str)(const char *);
typedef void *(*ptr_void)(void);
typedef const char *(*str_void)(void);
typedef void (*void_void)(void);
typedef void (*void_ptr)(void *);

/* After the start: import numpy and pythonfmu, release the GIL; the module that failed, or NULL. */
static const char *start_checks(int ok, ptr_str import, void_void print, void_ptr decref,
                                ptr_void save)
{
    static const char *const needed[] = {"numpy", "pythonfmu"};
    const char *missing = NULL;
    if (!ok)
        return NULL;
    for (size_t i = 0; i < 2 && !missing; ++i) {
        void *mod = import(needed[i]);
        if (mod) decref(mod);
        else { print(); missing = needed[i]; }
    }
    save(); /* release the GIL: pythonfmu takes it per call, from any thread */
    return missing;
}

/* Start the interpreter of libpython `py` with home and path set for the start only, and numpy's
 * OpenBLAS on one thread unless the host chose: with its worker threads a C host that never
 * finalises Python aborted at exit (free(): corrupted unsorted chunks) in 6 of 6 runs on a loaded
 * machine, and in none of 3 with one thread; later, unloaded, neither variant aborted in 20 runs.
 * The FMUs do no linear algebra large enough for the threads to matter. */
static int start_python(void *py, const struct config *c, const fmi2CallbackFunctions *f, fmi2String inst)
{
    str_void version = (str_void)dlsym(py, "Py_GetVersion");
    void_int init = (void_int)dlsym(py, "Py_InitializeEx");
    int_void ready = (int_void)dlsym(py, "Py_IsInitialized");
    ptr_str import = (ptr_str)dlsym(py, "PyImport_ImportModule");
    void_void print = (void_void)dlsym(py, "PyErr_Print");
    void_ptr decref = (void_ptr)dlsym(py, "Py_DecRef");
    ptr_void save = (ptr_void)dlsym(py, "PyEval_SaveThread");
    if (!version || !init || !ready || !import || !print || !decref || !save) {
        report(f, inst, "%s is not a libpython (no Py_InitializeEx). %s", c->libpython, fix_hint());
        return 0;
    }
    size_t n = strlen(c->version);
    const char *v = version();
    if (strncmp(v, c->version, n) != 0 || (v[n] != '.' && v[n] != ' ')) {
        report(f, inst, "libpython %s is Python %.12s, the FMU was built for %s. %s", c->libpython, v,
               c->version, fix_hint());
        return 0;
    }
    char *old_home, *old_path, *old_blas;
    swap_env("PYTHONHOME", c->home, &old_home);
    swap_env("PYTHONPATH", c->path, &old_path);
    swap_env("OPENBLAS_NUM_THREADS", getenv("OPENBLAS_NUM_THREADS") ? getenv("OPENBLAS_NUM_THREADS") : "1",
             &old_blas);
    init(0); /* 0: leave the host's signal handlers alone */
    int ok = ready();
    const char *missing = start_checks(ok, import, print, decref, save);
    restore_env("PYTHONHOME", old_home);
    restore_env("PYTHONPATH", old_path);
    restore_env("OPENBLAS_NUM_THREADS", old_blas);
    if (!ok || missing) {
        report(f, inst, "the Python of %s (home %s, path %s) cannot import %s. %s", c->libpython, c->home,
               c->path, missing ? missing : "its standard library", fix_hint());
        return 0;
    }
    return 1;
}

/* Make sure a usable interpreter runs in the process; 0 after reporting why not. */
static int ensure_python(const char *self, const fmi2CallbackFunctions *f, fmi2String inst)
{
    int_void running = (int_void)dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (running && running())
        return 1;
    char cfg[PATH_LEN];
    const char *slash = strrchr(self, '/');
    snprintf(cfg, sizeof cfg, "%.*s/../../resources/python.cfg", (int)(slash ? slash - self : 1),
             slash ? self : ".");
    struct config c;
    memset(&c, 0, sizeof c);
    if (!read_config(cfg, &c) && !getenv("PIG_TRANSIT_LIBPYTHON")) {
        report(f, inst, "cannot read %s. %s", cfg, fix_hint());
        return 0;
    }
    override(c.libpython, "PIG_TRANSIT_LIBPYTHON");
    override(c.home, "PIG_TRANSIT_PYTHONHOME");
    override(c.path, "PIG_TRANSIT_PYTHONPATH");
    if (!check_config(&c, cfg, f, inst))
        return 0;
    /* one start per process, also across the loaders of different FMUs: an flock on libpython */
    int fd = open(c.libpython, O_RDONLY | O_CLOEXEC);
    if (fd >= 0)
        flock(fd, LOCK_EX);
    running = (int_void)dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    int ok = running && running();
    if (!ok) {
        void *py = dlopen(c.libpython, RTLD_NOW | RTLD_GLOBAL);
        if (py)
            ok = start_python(py, &c, f, inst);
        else
            report(f, inst, "cannot load libpython %s: %s. %s", c.libpython, dlerror(), fix_hint());
    }
    if (fd >= 0)
        close(fd); /* releases the lock */
    return ok;
}

static void release_py_state(void);

/* dlopen <model>_py.so next to this library; 0 after reporting why not. */
static int load_real(const char *self, const fmi2CallbackFunctions *f, fmi2String inst)
{
    if (real_lib)
        return 1;
    char path[PATH_LEN];
    size_t n = strlen(self);
    if (n < 4 || strcmp(self + n - 3, ".so") != 0 || n + 4 >= sizeof path) {
        report(f, inst, "unexpected loader file name %s", self);
        return 0;
    }
    snprintf(path, sizeof path, "%.*s_py.so", (int)(n - 3), self);
    real_lib = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!real_lib)
        report(f, inst, "cannot load the FMU's Python library %s: %s. %s", path, dlerror(), fix_hint());
    else if (dlopen(self, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE)) /* this library stays, as its handler */
        atexit(release_py_state); /* registered after the library's exit handlers: runs before them */
    return real_lib != NULL;
}

/* -- the GUID check ------------------------------------------------------------------------------
 * pythonfmu never looks at fmuGUID, so the loader compares it with the guid attribute of the
 * model description beside the resources (<fmuResourceLocation>/../modelDescription.xml, which FMI
 * 2.0 places there: the resources folder of the unzipped FMU). Only the head of that file is read
 * (GUID_HEAD_MAX bytes, non-blocking: a FIFO or a device cannot hang or flood the host), into a
 * buffer on the stack (no allocation, nothing shared between threads). A host GUID that differs,
 * and a NULL or empty one, is refused. Without the model description the GUID cannot be checked and
 * the FMU runs (nothing else needs the file): when it was not extracted (fmpy's simulate_fmu extracts
 * only binaries/ and resources/, and passes the GUID it read from the same archive) a debug message
 * says so if the host turned logging on; when it is there but unreadable or without a guid in its
 * head, or the location is no file URI, a warning says so. */
#define GUID_HEAD_MAX 8192 /* bytes read [B]: the root element's guid is within the first 200 of ours */
#define GUID_MAX 256       /* longest guid value accepted [B] (ours: 36) */
#define STRINGIFY(x) #x
#define DECIMAL(x) STRINGIFY(x) /* a number macro as a string literal */

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* The percent-decoded path of a file URI (file:///p, file://localhost/p, file:/p) into out; 0 if
 * `uri` is NULL, not a local file URI, too long or holds an encoded NUL. */
static int uri_path(const char *uri, char *out, size_t n)
{
    if (!uri || strncmp(uri, "file:", 5) != 0)
        return 0;
    const char *p = uri + 5;
    if (p[0] == '/' && p[1] == '/') {
        p += 2;
        if (strncmp(p, "localhost", 9) == 0)
            p += 9;
    }
    if (*p != '/')
        return 0;
    size_t k = 0;
    for (; *p; ++p) {
        int c = (unsigned char)*p;
        if (c == '%' && hex_digit(p[1]) >= 0 && hex_digit(p[2]) >= 0) {
            c = hex_digit(p[1]) * 16 + hex_digit(p[2]);
            p += 2;
        }
        if (c == 0 || k + 1 >= n)
            return 0;
        out[k++] = (char)c;
    }
    out[k] = '\0';
    return 1;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* The guid attribute of the <fmiModelDescription> start tag in `xml` into out (n bytes); 0 if none. */
static int root_guid(const char *xml, char *out, size_t n)
{
    static const char tag[] = "<fmiModelDescription";
    const char *p = strstr(xml, tag);
    if (!p || !is_space(p[sizeof tag - 1]))
        return 0;
    for (p += sizeof tag - 1;;) {
        while (is_space(*p)) ++p;
        const char *name = p;
        while (*p && *p != '=' && *p != '>' && *p != '/' && !is_space(*p)) ++p;
        size_t name_len = (size_t)(p - name);
        while (is_space(*p)) ++p;
        if (!name_len || *p++ != '=')
            return 0; /* the end of the tag (or of the head read) without a guid */
        while (is_space(*p)) ++p;
        char quote = *p;
        const char *value = p + 1, *end = (quote == '"' || quote == '\'') ? strchr(value, quote) : NULL;
        if (!end)
            return 0;
        if (name_len == 4 && !strncmp(name, "guid", 4)) {
            if ((size_t)(end - value) >= n)
                return 0;
            memcpy(out, value, (size_t)(end - value));
            out[end - value] = '\0';
            return 1;
        }
        p = end + 1;
    }
}

static const char no_file[] = "does not exist (a host may extract only the binaries and resources, as fmpy's "
                              "simulate_fmu does)";

/* Read the guid of `file` into out; NULL on success, else why it could not be read (no_file if missing). */
static const char *file_guid(const char *file, char *out, size_t n)
{
    char head[GUID_HEAD_MAX + 1];
    int fd = open(file, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return errno == ENOENT ? no_file : "cannot be opened";
    size_t len = 0;
    ssize_t got;
    while (len < GUID_HEAD_MAX && (got = read(fd, head + len, GUID_HEAD_MAX - len)) > 0)
        len += (size_t)got;
    close(fd);
    head[len] = '\0';
    return root_guid(head, out, n) ? NULL : "has no guid attribute in its first " DECIMAL(GUID_HEAD_MAX) " bytes";
}

/* 0 after reporting that `guid` is not this FMU's; 1 if it is, or if that cannot be checked: a
 * warning, or only a debug message (with logging on) when the model description was not extracted. */
static int check_guid(fmi2String guid, fmi2String uri, const fmi2CallbackFunctions *f, fmi2String inst,
                      fmi2Boolean logging_on)
{
    char dir[PATH_LEN], file[PATH_LEN + 32], ours[GUID_MAX];
    const char *why = "is not named by a file URI";
    if (uri_path(uri, dir, sizeof dir)) {
        snprintf(file, sizeof file, "%s/../modelDescription.xml", dir);
        why = file_guid(file, ours, sizeof ours);
    }
    if (why) {
        if (why != no_file || logging_on)
            log_as(f, inst, why == no_file ? fmi2OK : fmi2Warning, "the GUID %.100s is not checked: the model "
                   "description beside the resources %.300s %s", guid ? guid : "NULL", uri, why);
        return 1;
    }
    if (guid && !strcmp(guid, ours))
        return 1;
    report(f, inst, "fmuGUID %.100s%s is not this FMU's GUID %s (%s): the host passed the GUID of another FMU "
           "or of another build of it; pass the guid of this FMU's modelDescription.xml",
           guid ? guid : "NULL", guid && !*guid ? "(empty)" : "", ours, file);
    return 0;
}

/* -- instances ------------------------------------------------------------------------------------
 * The host gets the loader's own instance, which holds pythonfmu's with a copy of the host's callbacks
 * and the instance name: a call the loader refuses is logged through the instance's logger, as the
 * slave's own refusals are. */
struct instance {
    fmi2Component real; /* pythonfmu's */
    fmi2CallbackFunctions functions;
    char name[]; /* the host's instanceName */
};

/* The loader's instance around pythonfmu's `c`; NULL (and `c` freed) after reporting when out of memory. */
static struct instance *wrap(fmi2Component c, fmi2String name, const fmi2CallbackFunctions *f)
{
    struct instance *self = malloc(sizeof *self + strlen(name) + 1);
    if (!self) {
        void (*free_real)(fmi2Component) = (void (*)(fmi2Component))dlsym(real_lib, "fmi2FreeInstance");
        if (free_real)
            free_real(c);
        report(f, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    self->real = c;
    self->functions = *f;
    strcpy(self->name, name);
    return self;
}

typedef fmi2Component (*instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                       const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);

EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                     fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean loggingOn)
{
    char self[PATH_LEN];
    if (!own_path(self, sizeof self)) {
        report(functions, instanceName, "the loader cannot find its own file (dladdr failed)");
        return NULL;
    }
    /* pythonfmu builds C++ strings from the name and location and calls the logger unchecked */
    if (!instanceName || !fmuResourceLocation || !functions || !functions->logger) {
        report(functions, instanceName, "fmi2Instantiate refused: the instance name, the resource location, the "
               "callback functions and their logger must not be NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) { /* pythonfmu would make a co-simulation slave anyway */
        report(functions, instanceName, "fmi2Instantiate refused: fmuType %d; this FMU is co-simulation only (%d)",
               (int)fmuType, (int)fmi2CoSimulation);
        return NULL;
    }
    if (!check_guid(fmuGUID, fmuResourceLocation, functions, instanceName, loggingOn))
        return NULL;
    while (__sync_lock_test_and_set(&start_lock, 1)) /* hosts may instantiate from several threads */
        sched_yield();
    int ready = ensure_python(self, functions, instanceName) && load_real(self, functions, instanceName);
    __sync_lock_release(&start_lock);
    if (!ready)
        return NULL;
    instantiate_t real = (instantiate_t)dlsym(real_lib, "fmi2Instantiate");
    if (!real) {
        report(functions, instanceName, "the FMU's Python library has no fmi2Instantiate");
        return NULL;
    }
    fmi2Component c = real(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
    struct instance *inst = c ? wrap(c, instanceName, functions) : NULL;
    if (inst) {
        while (__sync_lock_test_and_set(&start_lock, 1))
            sched_yield();
        ++live_instances;
        __sync_lock_release(&start_lock);
    }
    return inst;
}

/* pythonfmu keeps its PyState in a global shared_ptr. At exit a static destructor frees it, and
 * then the library's destructor function finalizePythonInterpreter releases the same control block
 * again: a use after free and a double free that abort a C host at exit ("free(): corrupted unsorted
 * chunks" in libgfortran's close_units, in about half the runs of PipelineFlow; valgrind shows the
 * read of freed memory; PythonFMU issue #229). Releasing the global ourselves once the last instance
 * is freed leaves both with nothing to do. The global is the PyState's only owner: pythonfmu 0.7.0's
 * createInstance builds the instance from its fmu_data copy before storing pyState in that copy, so
 * instances hold no reference. Releasing it therefore ends the PyState (its worker thread), never
 * Python: a PyState only finalises a Python it started, and here the loader or the host started it.
 * The next fmi2Instantiate makes a new PyState.
 *
 * A host that exits with instances alive (a Python script that just ends, without fmi2FreeInstance)
 * never gets there, and met the same double release at exit (valgrind: finalizePythonInterpreter
 * reads the PyState block the static destructor freed; "corrupted double-linked list" aborts now and
 * then). exit() runs handlers last registered first, so this function, registered as a handler just
 * after the dlopen that registered pythonfmu's static destructor, empties the global before it: both
 * then find nothing to release. Python is untouched (PyState only finalises a Python it started, never here: its thread
 * has already ended, and the join returns), so it is safe after a Python host's Py_Finalize; instances
 * still alive are neither freed nor called.
 * This library is then kept loaded (RTLD_NODELETE, like <model>_py.so) so the handler outlives a host's
 * dlclose: zig's atexit, unlike gcc's, does not run it at dlclose. Both callers run only once real_lib
 * is loaded (load_real registers the handler after its dlopen succeeded). */
static void release_py_state(void)
{
    void (*release)(void) = (void (*)(void))dlsym(real_lib, "finalizePythonInterpreter");
    if (release)
        release();
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

/* The real function `name`, looked up once; NULL before the first fmi2Instantiate. The forwarders
 * answer fmi2Error for it and for a NULL instance (pythonfmu would dereference it). */
static void *real_fn(const char *name, void **cache)
{
    if (!*cache && real_lib)
        *cache = dlsym(real_lib, name);
    return *cache;
}

static fmi2Status as_is(fmi2Status s) { return s; }

/* pythonfmu 0.7 answers any Python exception leaving a slave method with fmi2Fatal, its only failure
 * status for these calls. Every pig-transit slave method catches everything (fmu_support.fmi_slave)
 * and raises only to refuse an illegal call, after logging why and before changing anything (a
 * refused fmi2ExitInitializationMode leaves the documented refused state: getters answer, every step
 * is discarded). So a Fatal from the FORWARD_REFUSAL functions means "this call was refused" while the
 * instance, and every other instance, stays usable: fmi2Error in FMI 2.0's terms (fmi2Fatal would tell
 * the host that no instance of the FMU may be called again). fmi2DoStep and fmi2Reset keep pythonfmu's
 * statuses: the slave's step never raises (a refused step is fmi2Discard), so a Fatal there is an
 * exception that escaped a half-done step, and fmi2Reset re-creates the Python slave. */
static fmi2Status refusal(fmi2Status s) { return s == fmi2Fatal ? fmi2Error : s; }

/* -- NULL arguments -------------------------------------------------------------------------------
 * pythonfmu dereferences every pointer it is given: value-reference and value arrays, FMU states,
 * their pointers and buffers, status outputs. The loader refuses a NULL one the call needs (an array
 * of n > 0 elements, a state, an output) with fmi2Error and a logged reason, before pythonfmu sees
 * it; an empty call (n = 0) may pass NULL arrays, and is forwarded. Each check below is an expression
 * giving the reason, or NULL when the arguments are usable. */
static fmi2Status refuse(struct instance *self, const char *call, const char *why)
{
    log_as(&self->functions, self->name, fmi2Error, "%s refused: %s", call, why);
    return fmi2Error;
}

/* `why` if n > 0 and one of the arrays a, b, d is NULL, else NULL. */
static const char *null_array(size_t n, const void *a, const void *b, const void *d, const char *why)
{
    return n && (!a || !b || !d) ? why : NULL;
}

/* `a` if it is a reason, else `b`: the first of two checks that fails. */
static const char *first(const char *a, const char *b) { return a ? a : b; }

/* `why` if one of the n strings of `s` is NULL (pythonfmu copies each into a string), else NULL. */
static const char *null_string(size_t n, const fmi2String s[], const char *why)
{
    for (size_t k = 0; s && k < n; ++k)
        if (!s[k])
            return why;
    return NULL;
}

#define NULL_IS(p, why) (!(p) ? (why) : NULL)
#define ARRAYS_WHY "vr[] or value[] is NULL with nvr > 0"
#define ARRAYS(vr, n, v) null_array(n, vr, v, v, ARRAYS_WHY)
#define NO_CHECK NULL

#define FORWARD_AS(map, name, check, params, args)                                     \
    typedef fmi2Status(*name##_t) params;                                              \
    EXPORT fmi2Status name params                                                      \
    {                                                                                  \
        static void *fn;                                                               \
        name##_t p = (name##_t)real_fn(#name, &fn);                                    \
        struct instance *self = c;                                                     \
        const char *why;                                                               \
        if (!p || !c)                                                                  \
            return fmi2Error;                                                          \
        if ((why = (check)) != NULL)                                                   \
            return refuse(self, #name, why);                                           \
        c = self->real;                                                                \
        return map(p args);                                                            \
    }
#define FORWARD(name, check, params, args) FORWARD_AS(as_is, name, check, params, args)
#define FORWARD_REFUSAL(name, check, params, args) FORWARD_AS(refusal, name, check, params, args)

typedef const fmi2ValueReference *vrs;

EXPORT void fmi2FreeInstance(fmi2Component c)
{
    static void *fn;
    void (*p)(fmi2Component) = (void (*)(fmi2Component))real_fn("fmi2FreeInstance", &fn);
    struct instance *self = c;
    if (!p || !c)
        return;
    p(self->real);
    free(self);
    while (__sync_lock_test_and_set(&start_lock, 1))
        sched_yield();
    if (live_instances > 0 && --live_instances == 0)
        release_py_state();
    __sync_lock_release(&start_lock);
}

#define STATE_PTR "the FMUstate pointer is NULL"
#define STATE "the FMUstate is NULL"
#define BUFFER "serializedState[] is NULL"

/* FMI 2.0: a NULL state is ignored, and the freed state's pointer is set to NULL. */
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    static void *fn;
    fmi2Status (*p)(fmi2Component, fmi2FMUstate *) =
        (fmi2Status(*)(fmi2Component, fmi2FMUstate *))real_fn("fmi2FreeFMUstate", &fn);
    struct instance *self = c;
    if (!p || !c)
        return fmi2Error;
    if (!s)
        return refuse(self, "fmi2FreeFMUstate", STATE_PTR);
    if (!*s)
        return fmi2OK;
    fmi2Status status = refusal(p(self->real, s));
    if (status <= fmi2Warning)
        *s = NULL;
    return status;
}

FORWARD(fmi2SetDebugLogging, n && !cat ? "categories[] is NULL with nCategories > 0"
                                       : null_string(n, cat, "categories[] holds a NULL string"),
        (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]), (c, on, n, cat))
FORWARD_REFUSAL(fmi2SetupExperiment, NO_CHECK, (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                fmi2Boolean sd, fmi2Real t1), (c, td, tol, t0, sd, t1))
FORWARD_REFUSAL(fmi2EnterInitializationMode, NO_CHECK, (fmi2Component c), (c))
FORWARD_REFUSAL(fmi2ExitInitializationMode, NO_CHECK, (fmi2Component c), (c))
FORWARD_REFUSAL(fmi2Terminate, NO_CHECK, (fmi2Component c), (c))
FORWARD(fmi2Reset, NO_CHECK, (fmi2Component c), (c))
FORWARD_REFUSAL(fmi2GetReal, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, fmi2Real v[]), (c, vr, n, v))
FORWARD_REFUSAL(fmi2GetInteger, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, fmi2Integer v[]),
                (c, vr, n, v))
FORWARD_REFUSAL(fmi2GetBoolean, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, fmi2Boolean v[]),
                (c, vr, n, v))
FORWARD_REFUSAL(fmi2GetString, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, fmi2String v[]),
                (c, vr, n, v))
FORWARD_REFUSAL(fmi2SetReal, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, const fmi2Real v[]),
                (c, vr, n, v))
FORWARD_REFUSAL(fmi2SetInteger, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, const fmi2Integer v[]),
                (c, vr, n, v))
FORWARD_REFUSAL(fmi2SetBoolean, ARRAYS(vr, n, v), (fmi2Component c, vrs vr, size_t n, const fmi2Boolean v[]),
                (c, vr, n, v))
FORWARD_REFUSAL(fmi2SetString, n && (!vr || !v) ? ARRAYS_WHY : null_string(n, v, "value[] holds a NULL string"),
                (fmi2Component c, vrs vr, size_t n, const fmi2String v[]), (c, vr, n, v))
FORWARD_REFUSAL(fmi2GetFMUstate, NULL_IS(s, STATE_PTR), (fmi2Component c, fmi2FMUstate *s), (c, s))
FORWARD_REFUSAL(fmi2SetFMUstate, NULL_IS(s, STATE), (fmi2Component c, fmi2FMUstate s), (c, s))
FORWARD_REFUSAL(fmi2SerializedFMUstateSize, !s ? STATE : NULL_IS(n, "the size pointer is NULL"),
                (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n))
FORWARD_REFUSAL(fmi2SerializeFMUstate, !s ? STATE : NULL_IS(b, BUFFER),
                (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n))
FORWARD_REFUSAL(fmi2DeSerializeFMUstate, !b ? BUFFER : NULL_IS(s, STATE_PTR),
                (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s), (c, b, n, s))
FORWARD(fmi2GetDirectionalDerivative,
        first(null_array(nu, vu, du, du, "vUnknown_ref[] or dvUnknown[] is NULL with nUnknown > 0"),
              null_array(nk, vk, dk, dk, "vKnown_ref[] or dvKnown[] is NULL with nKnown > 0")),
        (fmi2Component c, vrs vu, size_t nu, vrs vk, size_t nk, const fmi2Real dk[], fmi2Real du[]),
        (c, vu, nu, vk, nk, dk, du))
FORWARD(fmi2SetRealInputDerivatives, null_array(n, vr, o, v, "vr[], order[] or value[] is NULL with nvr > 0"),
        (fmi2Component c, vrs vr, size_t n, const fmi2Integer o[], const fmi2Real v[]), (c, vr, n, o, v))
FORWARD(fmi2GetRealOutputDerivatives, null_array(n, vr, o, v, "vr[], order[] or value[] is NULL with nvr > 0"),
        (fmi2Component c, vrs vr, size_t n, const fmi2Integer o[], fmi2Real v[]), (c, vr, n, o, v))
FORWARD(fmi2DoStep, NO_CHECK, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior), (c, t, h, no_prior))
FORWARD(fmi2CancelStep, NO_CHECK, (fmi2Component c), (c))
#define VALUE "the value pointer is NULL"
FORWARD(fmi2GetStatus, NULL_IS(v, VALUE), (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v))
FORWARD(fmi2GetRealStatus, NULL_IS(v, VALUE), (fmi2Component c, const fmi2StatusKind k, fmi2Real *v), (c, k, v))
FORWARD(fmi2GetIntegerStatus, NULL_IS(v, VALUE), (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v),
        (c, k, v))
FORWARD(fmi2GetBooleanStatus, NULL_IS(v, VALUE), (fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v),
        (c, k, v))
FORWARD(fmi2GetStringStatus, NULL_IS(v, VALUE), (fmi2Component c, const fmi2StatusKind k, fmi2String *v),
        (c, k, v))
